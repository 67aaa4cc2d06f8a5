"""The report tests' checklist (science_test, disruption_test, radius_test): every check runs,
the failed ones are listed together at the end."""
import sys

fails = []


def check(cond, what):
    if not cond:
        fails.append(what)


def finish(name):
    """Exit 1 listing every failed check, or print that `name`'s checks all passed."""
    if fails:
        print("FAILED:\n  " + "\n  ".join(fails))
        sys.exit(1)
    print("%s: all checks passed" % name)
