"""Output files for the quadnav tools: written under a temporary name in the same directory and
renamed when complete (design "Conventions"), and SIGTERM/SIGINT turned into an exception that
unwinds through that cleanup (quadnav forwards both signals to its Python children)."""

import os
import signal
import tempfile

_UMASK = os.umask(0)
os.umask(_UMASK)


def write_atomically(path, write):
    """Calls write(f) on a binary temporary beside `path`, then renames it to `path`; on any
    exception (an Interrupted signal included) the temporary is removed. Returns `path`."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".part-", dir=directory)
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs are for reading
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


class Interrupted(BaseException):
    """SIGTERM/SIGINT: unwinds like KeyboardInterrupt, so write_atomically removes its temporary."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _raise_interrupted(signum, _frame):
    raise Interrupted(signum)


def raise_on_signals():
    """Without a handler SIGTERM would kill the interpreter before a temporary is removed."""
    signal.signal(signal.SIGTERM, _raise_interrupted)
    signal.signal(signal.SIGINT, _raise_interrupted)
