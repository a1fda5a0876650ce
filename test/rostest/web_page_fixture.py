#!/usr/bin/env python3
"""Run by web_page.test at launch time (a <param command=...>, which roslaunch runs before any node starts):
copy the VDP transfer functions to a scratch folder, so that the browser test edits a copy and never the
repository's file, and print the copy's folder (the param's value)."""
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
folder = sys.argv[1]
os.makedirs(folder, exist_ok=True)
shutil.copyfile(os.path.join(HERE, "..", "..", "transfer_functions", "vdp_husky.py"),
                os.path.join(folder, "vdp_husky.py"))
print(folder)
