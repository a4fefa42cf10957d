"""Reward Studio's Python worker: runs a user's reward_function.py as a DeepRacer worker does.

One request in, at most one response out, both JSON objects (natively one per line on the
pipes; in the browser, strings passed by Pyodide). Requests:

- {"op": "load", "run": R, "file": NAME, "code": TEXT}: a fresh module for run R (its own
  globals), executed once, as DeepRacer imports the file once per worker process.
- {"op": "call", "run": R, "params": [P, ...], "waypoints": W}: reward_function(P) for each P
  in order, with the run's module. `waypoints` (a list of [x, y]) is sent when it changes;
  each call's params["waypoints"] is a fresh list of (x, y) tuples, as DeepRacer's deep copy.
- {"op": "drop", "run": R}: forget run R (no response).
- {"op": "limit", "secs": S}: the time limit of a call from now on (no response).
- {"op": "lint", "file": NAME, "code": TEXT}: flake8 with the DeepRacer-on-AWS validator's
  flags -> {"ok": true, "problems": [{code, line, col, message}]}.
- {"op": "fix", "file": NAME, "code": TEXT}: the file rewritten so that flake8 passes where a
  tool can do it (autoflake drops unused imports and variables, autopep8 the E-code layout)
  -> {"ok": true, "code": TEXT}.
- {"op": "validate", "file": NAME, "code": TEXT, "inputs": {waypoints, cases}}: the validator's
  runtime tests -> {"ok": true, "results": ["pass: ..." | "FAIL ...", ...]}.
- {"op": "objects", "file": NAME, "code": TEXT, "layout": L, "time_trial": P}: the object-key
  checker (object_keys.py, prepended to this file) -> {"ok": true, "findings": [...]}.

Natively the worker also writes {"alive": true} between calls, at most every 0.1 s.

Responses: {"ok": true} for a load; {"ok": true, "rewards": [...], "output": TEXT} for calls,
or with "ok": false, the rewards before the failed call and "failure": {kind, message,
traceback, line}. The value of a call is float(result), as DeepRacer's SIM computes it; NaN,
+-inf and |r| > 1e5 fail as they fail the job there.
"""
import io
import json
import math
import sys
import traceback
import types

REWARD_LIMIT = 1e5
# What a failure keeps of the reward's printed output.
OUTPUT_LIMIT = 8000
MODULE_NAME = "customer_reward_function"
# This file's name in tracebacks (natively it is compiled from a string, in Pyodide too).
WORKER_FILE = (lambda: None).__code__.co_filename


class Timeout(BaseException):
    """Raised inside the reward function when a call runs past the time limit."""


class Run:
    def __init__(self, file_name, function):
        self.file_name = file_name
        self.function = function
        self.waypoints = []


runs = {}
# Seconds a call may take (0: no limit); natively enforced with SIGALRM.
time_limit_secs = 2.0
# Called after every call when set (the browser's worker: it tells the page it is alive).
progress = None
# Allowed by DeepRacer but not in the browser's Pyodide (their wheels are not on PyPI).
NOT_IN_THE_BROWSER = ("numpy", "scipy", "shapely")


def failure(kind, message, file_name=None, error=None):
    out = {"kind": kind, "message": message, "traceback": "", "line": None}
    if error is not None:
        # Drop the worker's own frames: the traceback starts in the user's file.
        tb = error.__traceback__
        while tb is not None and tb.tb_frame.f_code.co_filename == WORKER_FILE:
            tb = tb.tb_next
        out["traceback"] = "".join(traceback.format_exception(type(error), error, tb))
        lines = [f.lineno for f in traceback.extract_tb(tb) if f.filename == file_name]
        if isinstance(error, SyntaxError) and error.filename == file_name:
            lines.append(error.lineno)
        if lines:
            out["line"] = lines[-1]
    return out


def describe(error):
    text = str(error)
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def load(request):
    file_name = request["file"]
    module = types.ModuleType(MODULE_NAME)
    module.__file__ = file_name
    try:
        code = compile(request["code"], file_name, "exec")
        with limited():
            exec(code, module.__dict__)
    except Timeout:
        return {"ok": False, "failure": failure(
            "timed_out", f"loading the file ran past {time_limit_secs:g} s")}
    except ModuleNotFoundError as error:
        top = (error.name or "").split(".")[0]
        if sys.platform == "emscripten" and top in NOT_IN_THE_BROWSER:
            return {"ok": False, "failure": failure(
                "runtime",
                f"{file_name} imports {top}, which DeepRacer allows but the browser's Python "
                f"(Pyodide) does not have: run it with the desktop app or "
                f"`reward-studio simulate --python {file_name}` (CPython with {top} installed)",
                file_name, error)}
        return {"ok": False, "failure": failure("load", describe(error), file_name, error)}
    except BaseException as error:  # noqa: B902 - a SystemExit in the file is the file's error
        return {"ok": False, "failure": failure("load", describe(error), file_name, error)}
    function = module.__dict__.get("reward_function")
    if not callable(function):
        return {"ok": False, "failure": failure(
            "load", f"{file_name} defines no reward_function(params)")}
    runs[request["run"]] = Run(file_name, function)
    return {"ok": True}


def call(request):
    run = runs.get(request["run"])
    if run is None:
        return {"ok": False, "rewards": [], "output": "", "failure": failure(
            "runtime", "the reward file is not loaded")}
    if "waypoints" in request:
        run.waypoints = [tuple(w) for w in request["waypoints"]]
    rewards = []
    printed = io.StringIO()
    stdout = sys.stdout
    sys.stdout = printed
    try:
        for params in request["params"]:
            params["waypoints"] = list(run.waypoints)
            outcome = one_call(run, params)
            if isinstance(outcome, dict):
                return {"ok": False, "rewards": rewards, "failure": outcome,
                        "output": printed.getvalue()[-OUTPUT_LIMIT:]}
            rewards.append(outcome)
            if progress is not None:
                progress()
    finally:
        sys.stdout = stdout
    return {"ok": True, "rewards": rewards, "output": printed.getvalue()[-OUTPUT_LIMIT:]}


def one_call(run, params):
    """The reward of one call, or the failure (a dict) that stops the run."""
    try:
        with limited():
            result = run.function(params)
    except Timeout:
        return failure("timed_out", f"a call ran past {time_limit_secs:g} s")
    except BaseException as error:  # noqa: B902
        return failure("raised", describe(error), run.file_name, error)
    try:
        value = float(result)
    except BaseException as error:  # noqa: B902
        return failure("not_a_number",
                       f"reward_function returned {short_repr(result)}, which float() refuses: "
                       f"{describe(error)}")
    if not math.isfinite(value):
        return failure("not_finite", f"reward_function returned {value!r}")
    if abs(value) > REWARD_LIMIT:
        return failure("out_of_range", f"reward_function returned {value!r}, beyond +-1e5")
    return value


def short_repr(value):
    try:
        text = repr(value)
    except BaseException:  # noqa: B902
        text = f"a {type(value).__name__}"
    return text if len(text) <= 80 else text[:77] + "..."


class limited:
    """Raise Timeout in the running code after time_limit_secs (where signals exist)."""

    def __enter__(self):
        self.armed = signals is not None and time_limit_secs > 0
        if self.armed:
            signals.setitimer(signals.ITIMER_REAL, time_limit_secs)
        return self

    def __exit__(self, *exc):
        if self.armed:
            signals.setitimer(signals.ITIMER_REAL, 0)
        return False


def on_alarm(signum, frame):
    raise Timeout()


try:
    import signal as signals
    signals.setitimer  # Pyodide's signal module has SIGALRM but no timers
    signals.signal(signals.SIGALRM, on_alarm)
except (ImportError, AttributeError, ValueError, OSError):
    # No SIGALRM (Windows, Pyodide): the host enforces the limit.
    signals = None


# The validator's flake8 flags (DEEPRACER.md section 7).
FLAKE8_FLAGS = ["--select=E,F", "--ignore=E5,E226,E261"]


def lint(request):
    """flake8 as the validator runs it, on the text of a file (written to a scratch file)."""
    import os
    import tempfile
    try:
        from flake8.main.application import Application
    except ImportError as error:
        return {"ok": False, "failure": failure("runtime", f"flake8 is not available: {error}")}
    folder = tempfile.mkdtemp()
    path = os.path.join(folder, os.path.basename(request["file"]) or "reward_function.py")
    with open(path, "w", encoding="utf-8") as scratch:
        scratch.write(request["code"])
    report = os.path.join(folder, "report.txt")
    try:
        Application().run(FLAKE8_FLAGS + [
            "--jobs=1", "--format=%(row)d:%(col)d:%(code)s:%(text)s", "--output-file", report, path])
    except SystemExit:
        pass
    with open(report, encoding="utf-8") as lines:
        printed = lines.read()
    for scratch in (path, report):
        os.remove(scratch)
    os.rmdir(folder)
    problems = []
    for row in printed.splitlines():
        parts = row.split(":", 3)
        if len(parts) == 4 and parts[0].isdigit():
            problems.append({"line": int(parts[0]), "col": int(parts[1]), "code": parts[2],
                             "message": parts[3]})
    return {"ok": True, "problems": problems}


def fix(request):
    """What flake8 refuses, fixed by the tools that fix it: unused imports, then layout."""
    try:
        import autoflake
        import autopep8
    except ImportError as error:
        return {"ok": False,
                "failure": failure("runtime", f"the fixer needs autoflake and autopep8: {error}")}
    code = autoflake.fix_code(request["code"], remove_all_unused_imports=True,
                              remove_unused_variables=True)
    # Only the E codes the validator checks (not line length, arithmetic or comment spacing;
    # with "select" autopep8 would wrap long lines anyway, so the rest is ignored instead).
    code = autopep8.fix_code(code, options={"ignore": ["E5", "E226", "E261", "W"]})
    return {"ok": True, "code": code}


def validate(request):
    """The DeepRacer-on-AWS validator's runtime tests (DEEPRACER.md section 7) on a file's text:
    one parameter; no import at call time; each input on a freshly loaded module, returning a
    float in [-1e5, 1e5] within 5 s. One line per test, "pass: ..." or "FAIL ...". """
    global time_limit_secs
    import builtins
    import inspect
    import time
    inputs = request["inputs"]
    try:
        import numpy
        waypoints = numpy.array(inputs["waypoints"], dtype=float)
        kind = "a numpy array"
    except ImportError:
        waypoints = [tuple(w) for w in inputs["waypoints"]]
        kind = "a list of tuples (numpy is not installed)"
    file_name = request["file"]
    code = compile(request["code"], file_name, "exec")

    def fresh():
        module = types.ModuleType(MODULE_NAME)
        module.__file__ = file_name
        exec(code, module.__dict__)
        return module

    def case_params(case):
        params = dict(case["params"])
        params["waypoints"] = waypoints
        return params

    lines = []
    saved_limit, time_limit_secs = time_limit_secs, 5.0
    printed = io.StringIO()
    # What the file prints or warns is not the verdict.
    stdout, stderr, sys.stdout, sys.stderr = sys.stdout, sys.stderr, printed, printed
    try:
        try:
            with limited():
                module = fresh()
        except BaseException as error:  # noqa: B902
            return {"ok": True, "results": [f"FAIL import: {describe(error)}"]}
        function = getattr(module, "reward_function", None)
        if function is None:
            return {"ok": True, "results": ["FAIL no reward_function"]}
        if len(inspect.signature(function).parameters) != 1:
            lines.append("FAIL reward_function must take exactly one parameter")
        real_import = builtins.__import__

        def no_import(*args, **kwargs):
            raise ImportError("Import should be put at the top of file")

        builtins.__import__ = no_import
        try:
            with limited():
                function(case_params(inputs["cases"][0]))
            lines.append("pass: no import at call time")
        except ImportError as error:
            lines.append(f"FAIL import at call time: {error}")
        except BaseException:  # noqa: B902 - the other tests report what else it raises
            pass
        finally:
            builtins.__import__ = real_import
        for case in inputs["cases"]:
            label = case["label"]
            try:
                with limited():
                    call = fresh().reward_function
                    start = time.time()
                    result = call(case_params(case))
                    secs = time.time() - start
            except Timeout:
                lines.append(f"FAIL {label} input: took more than 5 s (the limit is 5 s)")
                continue
            except BaseException as error:  # noqa: B902
                lines.append(f"FAIL {label} input: raised {describe(error)}")
                continue
            if not isinstance(result, float):
                lines.append(f"FAIL {label} input: returned {type(result).__name__}, not a float")
            elif math.isnan(result) or math.isinf(result) or abs(result) > REWARD_LIMIT:
                lines.append(f"FAIL {label} input: returned {result!r}, outside [-1e5, 1e5]")
            elif secs > 5.0:
                lines.append(f"FAIL {label} input: took {secs:.2f} s (the limit is 5 s)")
            else:
                lines.append(f"pass: {label} input -> {result!r} ({secs * 1000:.1f} ms)")
    finally:
        sys.stdout, sys.stderr = stdout, stderr
        time_limit_secs = saved_limit
    lines.append(f"waypoints were given as {kind}")
    return {"ok": True, "results": lines}


def handle(line):
    """One request (JSON text); the response as JSON text, or None for none."""
    global time_limit_secs
    request = json.loads(line)
    op = request.get("op")
    if op == "load":
        response = load(request)
    elif op == "call":
        response = call(request)
    elif op == "drop":
        runs.pop(request["run"], None)
        return None
    elif op == "lint":
        response = lint(request)
    elif op == "fix":
        response = fix(request)
    elif op == "validate":
        response = validate(request)
    elif op == "objects":
        response = check_object_keys(request, progress)  # noqa: F821 - object_keys.py, prepended
    elif op == "limit":
        time_limit_secs = float(request["secs"])
        return None
    else:
        response = {"ok": False, "failure": failure("runtime", f"unknown request {op!r}")}
    return json.dumps(response, allow_nan=False)


def main():
    # The protocol keeps the real standard output; anything else written to file descriptor 1
    # (a print outside a call, a C extension) goes to standard error instead.
    import os
    import time
    global progress
    protocol = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    # Between calls, at most every 0.1 s, a line that says the worker is alive: the parent
    # stops a worker silent for longer than a call may take.
    last = [0.0]

    def alive():
        now = time.monotonic()
        if now - last[0] >= 0.1:
            last[0] = now
            protocol.write('{"alive": true}\n')
            protocol.flush()

    progress = alive
    for line in sys.stdin:
        if not line.strip():
            continue
        last[0] = time.monotonic()
        response = handle(line)
        if response is not None:
            protocol.write(response + "\n")
            protocol.flush()


# Natively run as a script on the pipes; in the browser's Pyodide the page calls handle().
if __name__ == "__main__" and sys.platform != "emscripten":
    main()
