"""CPython's rewards for a trace the web page wrote (`window.reward_studio.trace_json()`): the
reward file imported on its own, one module for the run, fed each line's params in order.

Usage: python3 tests/python/rescore_trace.py REWARD.py TRACE.jsonl
Prints one JSON object: calls, the largest relative difference, and the calls that differ by
more than 1e-12 relative (Pyodide's libm may differ from the native one in the last bit).
"""
import contextlib
import importlib.util
import io
import json
import sys
import warnings


def main():
    reward, trace = sys.argv[1], sys.argv[2]
    spec = importlib.util.spec_from_file_location("customer_reward_function", reward)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    worst, differ, calls = 0.0, 0, 0
    with open(trace) as lines:
        for line in lines:
            if not line.strip():
                continue
            step = json.loads(line)
            params = step["params"]
            params["waypoints"] = [tuple(w) for w in params["waypoints"]]
            with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                expected = float(module.reward_function(params))
            relative = abs(expected - step["reward"]) / max(abs(expected), 1e-300)
            worst = max(worst, relative if expected != step["reward"] else 0.0)
            differ += relative > 1e-12
            calls += 1
    print(json.dumps({"calls": calls, "max_relative": worst, "differ": differ}))


if __name__ == "__main__":
    main()
