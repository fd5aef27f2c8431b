"""``nhplan ARGV`` in a forked child of the test process, for the tests that kill a run with
kill -9 in the middle of its writes: a real process, killed for real, that starts where this
process is (its modules imported, its monkeypatches in place) instead of importing nhplan,
CasADi and matplotlib again (a second and a half of CPU a fresh interpreter spends before
the first figure).  What such a test checks is what the kill leaves on disk; how the process
began does not change how nhplan writes."""

import os
import sys


class Forked:
    """The command line's ``main(argv)`` run in a forked child, in the folder ``cwd``, its
    output thrown away; like :class:`subprocess.Popen`: ``poll``, ``send_signal``, ``wait``
    (the exit code, minus the signal for a killed child)."""

    def __init__(self, argv: list[str], cwd):
        sys.stdout.flush(), sys.stderr.flush()
        self.returncode = None
        self.pid = os.fork()
        if self.pid == 0:                                    # the child: never returns
            code = 3
            try:
                os.chdir(cwd)
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null, 1), os.dup2(null, 2)
                sys.stdout = sys.stderr = open(os.devnull, "w")
                from workbench.cli import main
                code = main(list(map(str, argv)))
            finally:
                os._exit(code if isinstance(code, int) else 3)   # no clean-up of the parent's

    def _reaped(self, flags: int):
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, flags)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def poll(self):
        return self._reaped(os.WNOHANG)

    def send_signal(self, signal: int) -> None:
        if self.returncode is None:
            os.kill(self.pid, signal)

    def wait(self) -> int:
        return self._reaped(0)
