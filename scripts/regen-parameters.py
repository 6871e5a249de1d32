#!/usr/bin/env python3
"""Rewrite the planner tables of docs/parameters.md (between the BEGIN/END planners markers)
from `corral planners --markdown`. Run from the repository root after `cargo build --release`."""
import pathlib
import subprocess

doc_path = pathlib.Path("docs/parameters.md")
doc = doc_path.read_text()
gen = subprocess.run(["target/release/corral", "planners", "--markdown"], capture_output=True, text=True, check=True).stdout
begin, end = "<!-- BEGIN planners -->\n", "<!-- END planners -->"
a = doc.index(begin) + len(begin)
b = doc.index(end)
doc_path.write_text(doc[:a] + gen.strip() + "\n" + doc[b:])
