"""Class ids and colours: stable, within rerun's u16, and never mixing the reserved ranges."""

from __future__ import annotations

import subprocess
import sys

from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench.viz import classes as C

names = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_-0123456789", min_size=1, max_size=16)


def test_known_categories_and_instances_have_fixed_ids() -> None:
    assert C.category_class_id("apple") == 101
    assert C.category_class_id("yogurt") == 112
    assert C.instance_class_id("bottle2") == 1302
    assert C.instance_class_id("mug6") == 1000 + 100 * 10 + 6
    assert C.object_class_id(None, None, "human") == C.ROLE_IDS["human"]
    assert C.object_class_id(None, "mug", "object") == C.category_class_id("mug")
    assert C.object_class_id("mug3", "mug", "object") == C.instance_class_id("mug3")
    assert C.object_class_id(None, None, None) == C.FOREGROUND


def test_unnamed_objects_keep_their_label_value_and_davis_colour() -> None:
    assert C.object_class_id(None, None, "object", 1) == 21
    assert C.object_class_id(None, None, None, 2) == 22
    assert C.object_class_id(None, None, "human", 2) == C.ROLE_IDS["human"]
    assert C.object_class_id(None, None, "object", 200) == C.ROLE_IDS["object"]
    table = {c.id: c for c in C.class_table()}
    assert (table[21].label, table[21].color) == ("object 1", (128, 0, 0))
    assert table[22].color == (0, 128, 0)


def test_every_ivos_instance_is_distinct() -> None:
    ids = {C.instance_class_id(f"{c}{n}") for c in C.CATEGORIES for n in range(1, 10)}
    assert len(ids) == len(C.CATEGORIES) * 9


@settings(deadline=None)  # a loaded 2-core CI machine must not fail on timing
@given(names)
def test_unknown_instances_stay_out_of_reserved_ranges(name: str) -> None:
    cid = C.instance_class_id(name)
    assert 0 <= cid <= 65535
    category, number = C._split_instance(name)
    if category in C.CATEGORIES and number is not None and number < 100:
        assert 1100 <= cid < 2300
    else:
        assert 2300 <= cid <= 65535


@settings(deadline=None)  # a loaded 2-core CI machine must not fail on timing
@given(names)
def test_unknown_categories_stay_in_their_range(name: str) -> None:
    cid = C.category_class_id(name)
    assert (101 <= cid <= 112) if name in C.CATEGORIES else (200 <= cid < 1000)


@settings(deadline=None)  # a loaded 2-core CI machine must not fail on timing
@given(st.lists(names, max_size=8), st.lists(names, max_size=4))
def test_class_table_is_sorted_unique_and_order_free(instances: list[str],
                                                      categories: list[str]) -> None:
    table = C.class_table(instances, categories)
    ids = [c.id for c in table]
    assert ids == sorted(set(ids))
    assert table == C.class_table(list(reversed(instances)), list(reversed(categories)))
    for c in table:
        assert all(0 <= v <= 255 for v in c.color)
    by_id = {c.id: c.label for c in table}
    for inst in instances:
        assert C.instance_class_id(inst) in by_id


def test_ids_do_not_depend_on_the_process_hash_seed() -> None:
    # load classes.py alone (the package would import rerun: slow in a subprocess)
    code = ("import importlib.util as u; s = u.spec_from_file_location('c', "
            f"{C.__file__!r}); m = u.module_from_spec(s); import sys; sys.modules['c'] = m; "
            "s.loader.exec_module(m); "
            "print(m.instance_class_id('widget7'), m.instance_class_id('zz'), "
            "m.instance_color('widget7'), m.category_class_id('thing'))")
    outs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env={"PYTHONHASHSEED": seed}, check=True).stdout
            for seed in ("1", "2")}
    assert len(outs) == 1 and len(next(iter(outs)).split()) == 6
