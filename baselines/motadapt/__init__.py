"""MotAdapt, the reference segmenter of ivos-bench (docs/motadapt.md).

A two-stream motion + appearance *teacher* gives pseudo-labels on the frames a human
shows the robot; they adapt an appearance-only *student*, which then segments every
frame alone. Heavy modules (torch) are imported by the submodules that need them.
"""

from __future__ import annotations
