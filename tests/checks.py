"""The pass/fail tally shared by the CLI test scripts (cli_test.py, reliability_test.py,
hostile/hostile_test.py): each check prints its failure at once, and finish() prints the tally
and exits non-zero if any check failed (or, with need_passes, if none ran)."""
import sys


class Checks:
    def __init__(self, label=""):
        self.label, self.passed, self.failed = label, 0, 0

    def __call__(self, name, cond, detail=""):
        if cond:
            self.passed += 1
        else:
            self.failed += 1
            print(f"FAIL {name} {detail}")

    def finish(self, need_passes=False):
        prefix = f"{self.label}: " if self.label else ""
        print(f"{prefix}{self.passed} passed, {self.failed} failed")
        sys.exit(1 if self.failed or (need_passes and not self.passed) else 0)
