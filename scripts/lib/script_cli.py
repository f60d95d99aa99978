"""Command-line plumbing shared by the Python scripts: list options, the binary check and
the top-level error handling (bad or damaged input ends with one line naming it, exit 2; a
failed granosim command passes on its exit code)."""
import argparse
import contextlib
import os
import signal
import sys


def _list(text, kind, positive):
    items = [v.strip() for v in text.split(",")]
    if not any(items):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list, found '{text}'")
    out = []
    for v in items:
        if not v:
            raise argparse.ArgumentTypeError(f"empty item in '{text}'")
        try:
            x = kind(v)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {'integers' if kind is int else 'numbers'}, found '{v}' in '{text}'")
        if positive and not x > 0:
            raise argparse.ArgumentTypeError(f"expected positive values, found '{v}' in '{text}'")
        out.append(x)
    return out


def ints(text):
    """argparse type: a non-empty list of integers, "21,22,23"."""
    return _list(text, int, False)


def positive_ints(text):
    return _list(text, int, True)


def floats(text):
    """argparse type: a non-empty list of numbers, "0.3,1,3"."""
    return _list(text, float, False)


def positive_floats(text):
    return _list(text, float, True)


def positive_int(text):
    """A whole number >= 1 (--threads, --jobs): refused by argparse before anything runs."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, found '{text}'")
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, found '{text}'")
    return v


def positive_float(text):
    """argparse type: one number > 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, found '{text}'")
    if not x > 0 or x == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, found '{text}'")
    return x


def description(doc):
    """The --help description of a script: the first paragraph of its docstring, on one line
    (its first line alone can stop mid-sentence)."""
    return " ".join(doc.strip().split("\n\n")[0].split())


def executable(path, who):
    """Exits with a message unless `path` is an executable file."""
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        sys.exit(f"{who}: {path} is not an executable file: build it first "
                 "(scripts/build), or give --bin / GRANOSIM_BIN")
    return path


def granosim_binary(path, who):
    """The granosim binary a script runs: `path` (its --bin), else $GRANOSIM_BIN, else the
    project's build/granosim; exits with a message unless it is an executable file."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    return executable(
        path or os.environ.get("GRANOSIM_BIN") or os.path.join(root, "build", "granosim"), who)


@contextlib.contextmanager
def reading(path):
    """Marks what is read inside the block: an error there (a truncated row, a damaged HDF5
    file) is reported by run_main with the file's path."""
    try:
        yield
    except Exception as e:
        if not hasattr(e, "granosim_input"):
            e.granosim_input = path
        raise


def child_failed(message, rc):
    """Ends the script after a granosim command failed, with the command's own exit code when
    it is one of granosim's (2 bad input, 3 numerical failure, 4 not converged), else 1."""
    print(message, file=sys.stderr)
    sys.exit(rc if rc in (2, 3, 4) else 1)


def child_pids(pid):
    """The processes whose parent is pid (Linux /proc)."""
    out = []
    with contextlib.suppress(OSError):
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            with contextlib.suppress(OSError, ValueError, IndexError):
                with open(f"/proc/{entry}/stat") as f:
                    # pid (comm) state ppid ...: comm may hold spaces, so split after ')'
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(entry))
    return out


def run_main(main, name):
    """Runs main(). Anything it did not foresee (a truncated CSV, a damaged HDF5 or YAML file,
    an output path that cannot be written) ends with one line and exit code 2 instead of a
    Python traceback; GRANOSIM_TRACEBACK=1 shows the traceback. SIGTERM ends it with 143
    like SIGINT with 130, through an exception, so that the granosim command it waits for
    (subprocess.run) is killed with it instead of running on alone."""
    def terminated(signum, frame):
        # The children first (granosim runs started by worker threads too, which the
        # exception does not reach): each ends its run as interrupted.
        for pid in child_pids(os.getpid()):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGTERM)
        raise SystemExit(143)
    signal.signal(signal.SIGTERM, terminated)
    try:
        main()
    except KeyboardInterrupt:
        sys.exit(130)
    except SystemExit as e:
        # sys.exit("message"): the script's own check of its input or arguments; Python
        # would end it with status 1, the project's code for bad input is 2.
        if isinstance(e.code, str):
            print(e.code, file=sys.stderr)
            sys.exit(2)
        raise
    except Exception as e:  # noqa: BLE001 (the point: no traceback for bad input)
        if os.environ.get("GRANOSIM_TRACEBACK"):
            raise
        what = str(e).strip().splitlines()[0] if str(e).strip() else ""
        where = getattr(e, "granosim_input", None)
        print(f"{name}: error: {where + ': ' if where else ''}"
              f"{type(e).__name__}{': ' + what if what else ''} "
              f"({'this file is damaged or not' if where else 'an input or output is missing, damaged or not'}"
              " what this script reads; GRANOSIM_TRACEBACK=1 shows where)", file=sys.stderr)
        sys.exit(2)
