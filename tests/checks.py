"""The pass/fail tally shared by the CLI test scripts (cli_test.py, reliability_test.py,
hostile/hostile_test.py): each check prints its failure at once, and finish() prints the tally
and exits non-zero if any check failed (or, with need_passes, if none ran).

Watched runs a process and waits for a line it prints, so that a test acts on what the process
says it has done (a pass completed, an interrupt received) rather than on how long it has run."""
import subprocess
import sys
import threading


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


class Watched:
    """A process whose stderr is read line by line as it runs."""

    def __init__(self, args, cwd=None):
        self.proc = subprocess.Popen([str(a) for a in args], cwd=cwd, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, errors="replace")
        self.lines, self.cond = [], threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stderr:
            with self.cond:
                self.lines.append(line)
                self.cond.notify_all()
        with self.cond:
            self.lines.append(None)  # end of stream
            self.cond.notify_all()

    def wait_for(self, phrase, bound=120):
        """True once a line containing `phrase` is printed; False if stderr ends first or
        `bound` seconds pass (a hang detector, not a speed goal)."""
        with self.cond:
            return self.cond.wait_for(
                lambda: any(line is None or phrase in line for line in self.lines),
                timeout=bound) and any(line and phrase in line for line in self.lines)

    def send(self, sig):
        self.proc.send_signal(sig)

    def finish(self, bound=120):
        """Waits for the end: (exit code, all of stderr); None as exit code after `bound` s."""
        try:
            self.proc.wait(timeout=bound)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            self.reader.join()
            return None, "".join(line for line in self.lines if line)
        self.reader.join()
        return self.proc.returncode, "".join(line for line in self.lines if line)
