"""C compiled to a shared library by the system's compiler in a background process.

The compiler is the cost of CasADi's JIT: on the 256-state RLC ladder gcc takes 0.3 to 2.7 s
(by the machine's load) where CasADi writes the C source in 0.02-0.06 s. So the CasADi route
writes the source in the calling thread and leaves the compiler to a child process
(`subprocess.Popen`: no lock of the interpreter held, nothing of CasADi shared between
threads). A run asks `Compilation.poll` whether the library is ready and never waits for it.
`wait_for_compilations` joins the pending compilations, for tests and benchmarks that must
not depend on when the compiler finishes. At exit, compilers still running are stopped and
the process's folder of generated files is removed.
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Sequence

__all__ = ["Compilation", "running", "wait_for_compilations", "without_duplicates",
           "work_folder"]

# Compilations started by this process and not yet seen finished.
_PENDING: list[Compilation] = []


class Compilation:
    """One C file being compiled to a shared library in a child process.

    Parameters
    ----------
    source : str
        The C file.
    library : str
        The shared library to write.
    compiler : str
        The compiler's command (``gcc``, ``cc``, ``clang``, or ``$CC``).
    flags : sequence of str, optional
        Flags besides ``-fPIC -shared``.

    Attributes
    ----------
    elapsed : float or None
        Seconds from the start until the compiler was seen finished (by `poll`, `wait`
        or `stop`; None until then).
    error : str or None
        The compiler's last line of messages when it failed.

    Raises
    ------
    OSError
        When the compiler cannot be started.

    Examples
    --------
    >>> import os, shutil
    >>> folder = work_folder()
    >>> source = os.path.join(folder, "doc_example.c")
    >>> with open(source, "w") as handle:
    ...     _ = handle.write("int answer(void) { return 42; }\\n")
    >>> if shutil.which("cc"):
    ...     job = Compilation(source, source[:-2] + ".so", "cc")
    ...     print(job.wait(), os.path.exists(job.library))
    ... else:
    ...     print(True, True)
    True True
    """

    def __init__(self, source: str, library: str, compiler: str,
                 flags: Sequence[str] = ()):
        self.source, self.library = source, library
        self.elapsed: float | None = None
        self.error: str | None = None
        self._log = library + ".log"
        self._owner = os.getpid()
        self._started = time.perf_counter()
        with open(self._log, "wb") as log:
            self._process = subprocess.Popen(
                [compiler, "-fPIC", "-shared", *flags, source, "-o", library],
                stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                cwd=os.path.dirname(library) or None, start_new_session=True)
        _reap()
        _PENDING.append(self)

    def poll(self) -> bool | None:
        """Whether the library was made: None while the compiler runs (this never waits).

        Returns
        -------
        bool or None
            True when the library is ready, False when the compiler failed (`error` says
            why), None while it runs.

        Examples
        --------
        >>> source = os.path.join(work_folder(), "doc_poll.c")
        >>> with open(source, "w") as handle:
        ...     _ = handle.write("int two(void) { return 2; }\\n")
        >>> if shutil.which("cc"):
        ...     job = Compilation(source, source[:-2] + ".so", "cc")
        ...     print(job.poll() in (None, True), wait_for_compilations(), job.poll())
        ... else:
        ...     print(True, True, True)
        True True True
        """
        if os.getpid() != self._owner:  # a forked child: the compiler is its parent's
            self.error = self.error or "the compiler was started by another process"
            if self in _PENDING:
                _PENDING.remove(self)
            return False
        code = self._process.poll()
        if code is None:
            return None
        return self._finished(code)

    def wait(self, timeout: float | None = None) -> bool | None:
        """Wait for the compiler (at most `timeout` seconds) and say whether it made the library.

        Parameters
        ----------
        timeout : float, optional

        Returns
        -------
        bool or None
            As `poll`: None when the compiler still runs after `timeout`.

        Examples
        --------
        >>> source = os.path.join(work_folder(), "doc_wait.c")
        >>> with open(source, "w") as handle:
        ...     _ = handle.write("int three(void) { return 3; }\\n")
        >>> if shutil.which("cc"):
        ...     print(Compilation(source, source[:-2] + ".so", "cc").wait(timeout=60.0))
        ... else:
        ...     print(True)
        True
        """
        if os.getpid() != self._owner:
            return self.poll()
        try:
            code = self._process.wait(timeout)
        except subprocess.TimeoutExpired:
            return None
        return self._finished(code)

    def remove(self) -> None:
        """Remove the source, the library and the compiler's messages (once loaded).

        Examples
        --------
        >>> source = os.path.join(work_folder(), "doc_remove.c")
        >>> with open(source, "w") as handle:
        ...     _ = handle.write("int four(void) { return 4; }\\n")
        >>> if shutil.which("cc"):
        ...     job = Compilation(source, source[:-2] + ".so", "cc")
        ...     _ = job.wait()
        ...     job.remove()
        >>> os.path.exists(source)
        False
        """
        for path in (self.source, self.library, self._log):
            with contextlib.suppress(OSError):
                os.remove(path)

    def stop(self) -> None:
        """Stop the compiler if it still runs (the library is then never made).

        Examples
        --------
        >>> source = os.path.join(work_folder(), "doc_stop.c")
        >>> with open(source, "w") as handle:
        ...     _ = handle.write("int one(void) { return 1; }\\n")
        >>> if shutil.which("cc"):
        ...     job = Compilation(source, source[:-2] + ".so", "cc")
        ...     job.stop()
        ...     print(job.poll() is not None)
        ... else:
        ...     print(True)
        True
        """
        if os.getpid() != self._owner:
            self.poll()
            return
        if self._process.poll() is None:
            # the compiler and the programs it started (cc1, as): their own process group
            with contextlib.suppress(OSError):
                os.killpg(self._process.pid, signal.SIGKILL)
        self._process.wait()
        self._finished(self._process.returncode)

    def _finished(self, code: int) -> bool:
        if self.elapsed is None:
            self.elapsed = time.perf_counter() - self._started
            if self in _PENDING:
                _PENDING.remove(self)
            if code or not os.path.exists(self.library):
                try:
                    with open(self._log, encoding="utf-8", errors="replace") as log:
                        lines = [line.strip() for line in log if line.strip()]
                except OSError:
                    lines = []
                self.error = lines[-1] if lines else f"exit status {code}"
        return self.error is None


def wait_for_compilations(timeout: float | None = None) -> bool:
    """Wait for every C compilation this process has pending (tests and benchmarks call it,
    so that what they check does not depend on when the compiler finishes).

    The runs that follow find the compiled integrators ready; a run itself never waits.

    Parameters
    ----------
    timeout : float, optional
        At most this many seconds in all; no limit by default.

    Returns
    -------
    bool
        True when no compilation is left running.

    Examples
    --------
    >>> wait_for_compilations()
    True
    """
    end = None if timeout is None else time.perf_counter() + timeout
    for job in tuple(_PENDING):  # each one leaves the list when it ends
        left = None if end is None else max(end - time.perf_counter(), 0.0)
        job.wait(left)
    return not _PENDING


def running() -> int:
    """How many C compilations of this process are running now.

    Returns
    -------
    int

    Examples
    --------
    >>> wait_for_compilations()
    True
    >>> running()
    0
    """
    _reap()
    return len(_PENDING)


@functools.lru_cache(maxsize=1)
def work_folder() -> str:
    """A temporary folder of this process for generated C and compiled libraries (removed at
    exit; never the current folder).

    Returns
    -------
    str

    Examples
    --------
    >>> os.path.isdir(work_folder())
    True
    """
    folder = tempfile.mkdtemp(prefix="bondsim-jit-")
    atexit.register(_clean, folder, os.getpid())
    return folder


# The head of a function of CasADi's generated C (`CodeGenerator`), its body up to a "}" alone
# on a line.
_FUNCTION = re.compile(r"static int (casadi_f\d+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
                       r"casadi_int\* iw, casadi_real\* w, int mem\) \{")


def without_duplicates(source: str) -> str:
    """CasADi's generated C with the body of each function that repeats an earlier one's
    word for word replaced by a call of that one (an integrator's source holds its DAE
    twice, as the oracle and as the right-hand side it calls: 30-40 % of the compiler's time).

    The same statements run on the same arguments: the results are the same, bit for bit.

    Parameters
    ----------
    source : str

    Returns
    -------
    str

    Examples
    --------
    >>> head = ("static int casadi_f{}(const casadi_real** arg, casadi_real** res, "
    ...         "casadi_int* iw, casadi_real* w, int mem) {{")
    >>> body = "  res[0][0] = 2*arg[0][0];\\n  return 0;"
    >>> text = "\\n".join([head.format(0), body, "}", head.format(1), body, "}", ""])
    >>> print(without_duplicates(text).split("\\n")[5])
      return casadi_f0(arg, res, iw, w, mem);
    """
    lines = source.split("\n")
    out: list[str] = []
    first: dict[str, str] = {}  # a body -> the function that has it
    i = 0
    while i < len(lines):
        head = _FUNCTION.fullmatch(lines[i])
        end = lines.index("}", i) if head and "}" in lines[i:] else -1
        if end < 0:
            out.append(lines[i])
            i += 1
            continue
        body = "\n".join(lines[i + 1:end])
        out.append(lines[i])
        if body in first:
            out.append(f"  return {first[body]}(arg, res, iw, w, mem);")
        else:
            first[body] = head.group(1)
            out.extend(lines[i + 1:end])
        out.append("}")
        i = end + 1
    return "\n".join(out)


def _reap() -> None:
    """Forget the compilations that ended (their processes reaped)."""
    for job in tuple(_PENDING):  # each one leaves the list when it ends
        job.poll()


def _clean(folder: str, owner: int) -> None:
    """At exit: stop the compilers still running and remove the folder, in the process that
    made it only (a forked child inherits the exit handlers)."""
    if os.getpid() != owner:
        return
    for job in tuple(_PENDING):  # each one leaves the list when it ends
        job.stop()
    shutil.rmtree(folder, ignore_errors=True)
