"""Every .ini shipped with revreplay (presets, sweep configs) parses with Python's configparser,
the first tool a user reaches for: no repeated sections or keys, and every value readable."""
import configparser
import glob
import os
import sys

root = sys.argv[1]
files = sorted(glob.glob(os.path.join(root, "models", "*.ini")) + glob.glob(os.path.join(root, "experiments", "*.ini"))
               + glob.glob(os.path.join(root, "validation", "*.ini")))
assert len(files) >= 10, files
failed = 0
for f in files:
    c = configparser.ConfigParser()
    try:
        with open(f, encoding="utf-8") as fh:
            c.read_file(fh)
        n = sum(len(dict(c[s])) for s in c.sections())
        assert n > 0, "no keys"
    except Exception as e:  # noqa: BLE001 - report every file, then fail
        failed += 1
        print(f"FAIL {os.path.relpath(f, root)}: {type(e).__name__}: {e}")
    else:
        print(f"ok   {os.path.relpath(f, root)} ({len(c.sections())} sections, {n} keys)")
sys.exit(1 if failed else 0)
