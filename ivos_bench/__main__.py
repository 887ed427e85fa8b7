from ivos_bench.cli import main

main()
