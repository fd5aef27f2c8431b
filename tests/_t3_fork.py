"""``nhplan ARGV`` in a forked child of the test process, for the tests that kill a run with
kill -9 in the middle of its writes: a real process, killed for real, that starts where this
process is (its modules imported, its monkeypatches in place) instead of importing nhplan,
CasADi and matplotlib again (a second and a half of CPU a fresh interpreter spends before
the first figure).  What such a test checks is what the kill leaves on disk; how the process
began does not change how nhplan writes."""

import os
import sys
import tempfile
from types import SimpleNamespace


class Forked:
    """The command line's ``main(argv)`` run in a forked child, in the folder ``cwd``, after
    ``before()`` (in the child: e.g. a resource limit), its output written to the file
    descriptors ``stdout`` and ``stderr`` (default: thrown away); like
    :class:`subprocess.Popen`: ``poll``, ``send_signal``, ``wait`` (the exit code, minus the
    signal for a killed child)."""

    def __init__(self, argv: list[str], cwd, before=None, stdout: int | None = None,
                 stderr: int | None = None):
        sys.stdout.flush(), sys.stderr.flush()
        self.returncode = None
        self.pid = os.fork()
        if self.pid == 0:                                    # the child: never returns
            code = 3
            try:
                os.chdir(cwd)
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null if stdout is None else stdout, 1)
                os.dup2(null if stderr is None else stderr, 2)
                sys.stdout = open(1, "w", closefd=False)
                sys.stderr = open(2, "w", closefd=False)
                if before is not None:
                    before()
                from workbench.cli import main
                code = main(list(map(str, argv)))
            finally:
                sys.stdout.flush(), sys.stderr.flush()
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


def run_forked(argv: list[str], cwd, before=None) -> SimpleNamespace:
    """``nhplan ARGV`` to its end in a forked child (:class:`Forked`): its exit code, stdout
    and stderr, as :func:`subprocess.run` reports them."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        code = Forked(argv, cwd, before, out.fileno(), err.fileno()).wait()
        out.seek(0), err.seek(0)
        return SimpleNamespace(returncode=code, stdout=out.read(), stderr=err.read())
