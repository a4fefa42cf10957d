"""The object-key checker: what a reward_function.py gets wrong about the object keys of params
(OBJECTS.md sections 6-11), found by reading the file and by running it on a standard layout.

It is prepended to the worker (src/python/worker.py), whose "objects" request calls
check_object_keys(request):

    {"op": "objects", "file": NAME, "code": TEXT,
     "layout": {"label": TEXT, "tracks": [{"track": ID, "waypoints": [[x, y], ...],
                                           "cases": [{"at": TEXT, "params": P}, ...]}]},
     "time_trial": P}
    -> {"ok": true, "findings": [{"line", "rule", "section", "message"}, ...], "reads_objects"}

Reading: a small data-flow pass over the file's abstract syntax tree follows each value that
comes from params (through names, subscripts, arithmetic and calls of the file's own
functions) and tags it with what it is: an object list, an element of one, closest_objects'
prev or next, the car's heading, progress, ... A finding is a use that the simulator's
definition of the key makes wrong. Running: every case of the layout is a call with the
simulator's own object keys; a term the file computes from the object keys (a variable set
under a test of them) that holds one value at every position never fires.
"""
import ast
import sys

OBJECT_LISTS = ("objects_location", "objects_distance", "objects_distance_from_center",
                "objects_left_of_center", "objects_heading", "objects_speed")
# Keys DeepRacer-on-AWS's validator does not put in its test input (DEEPRACER.md section 7).
NOT_IN_VALIDATOR = ("projection_distance", "objects_distance_from_center", "sim_time")
# The car's keys whose meaning an object rule needs.
CAR_TAGS = {"heading": "heading", "progress": "progress", "track_length": "track_length",
            "projection_distance": "projection"}
DISTANCE = "elem:objects_distance"
HEADING = "elem:objects_heading"
INDEX_TAGS = frozenset(("prev", "next", "index"))
# Exceptions whose handler makes an index safe.
GUARDING_EXCEPTIONS = ("IndexError", "LookupError", "Exception", "BaseException")
NONE = frozenset()


def is_object_tag(tag):
    return (tag.startswith("list:") or tag.startswith("elem:")
            or tag in ("closest", "prev", "next", "index", "gap", "count", "camera", "spacing"))


def object_tags(tags):
    return frozenset(t for t in tags if is_object_tag(t))


def key_tags(key):
    if key in OBJECT_LISTS:
        return frozenset(("list:" + key,))
    if key == "closest_objects":
        return frozenset(("closest",))
    if key == "object_in_camera":
        return frozenset(("camera",))
    if key in CAR_TAGS:
        return frozenset((CAR_TAGS[key],))
    return NONE


def dotted(node):
    """`math.radians` for an attribute chain of names, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


def number(node):
    """The value of a numeric literal (with its sign), else None."""
    sign = 1.0
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
        node = node.operand
    if (isinstance(node, ast.Constant) and isinstance(node.value, (int, float))
            and not isinstance(node.value, bool)):
        return sign * node.value
    return None


def ends_flow(body):
    return bool(body) and isinstance(body[-1], (ast.Return, ast.Raise, ast.Continue, ast.Break))


class Context:
    def __init__(self, function, env, guarded):
        self.function = function
        self.env = env
        self.control = NONE
        self.guarded = guarded
        self.returns = set()
        # Under a test of module constants alone (`if SOME_SWITCH:`): code a setting turns on.
        self.switched = False


class Reading:
    """The findings of reading a file (the static half of the checker)."""

    def __init__(self, tree):
        self.functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
        # Module-level names bound to literals: the file's settings.
        self.constants = {t.id for n in tree.body if isinstance(n, ast.Assign)
                          and isinstance(n.value, ast.Constant)
                          for t in n.targets if isinstance(t, ast.Name)}
        self.findings = {}
        self.reads_objects = False
        self.used = set()
        self.prev_lines = []
        # (function, variable) -> assignment lines, for the terms the run watches.
        self.terms = {}
        # (function, test line, first body line, test text) of tests on object keys.
        self.branches = []
        self.analysed = {}
        self.depth = 0

    def flag(self, node, rule, section, message, subject=None):
        """A finding at `node`; findings of one rule on one `subject` (a variable, a function)
        are one finding that lists its other lines."""
        line = getattr(node, "lineno", 0)
        key = (rule, subject) if subject is not None else (rule, line)
        found = self.findings.get(key)
        if found is None:
            self.findings[key] = {"line": line, "rule": rule, "section": section,
                                  "message": message, "also": []}
        elif line != found["line"] and line not in found["also"]:
            found["also"].append(line)

    def text(self, node):
        try:
            return ast.unparse(node)
        except Exception:  # noqa: B902 - only a label
            return "this expression"

    # Functions and statements.

    def function(self, node, arg_tags, guarded):
        key = (node.name, tuple(arg_tags), guarded)
        if key in self.analysed:
            return self.analysed[key]
        self.analysed[key] = NONE
        if self.depth > 6:
            return NONE
        self.depth += 1
        env = {}
        names = [a.arg for a in node.args.posonlyargs + node.args.args]
        for i, name in enumerate(names):
            env[name] = arg_tags[i] if i < len(arg_tags) else NONE
        ctx = Context(node.name, env, guarded)
        self.block(node.body, ctx)
        self.depth -= 1
        result = frozenset().union(*ctx.returns) if ctx.returns else NONE
        self.analysed[key] = result
        return result

    def block(self, body, ctx):
        for statement in body:
            self.statement(statement, ctx)

    def is_setting(self, test):
        """Whether `test` reads nothing but the file's module-level constants."""
        names = [n for n in ast.walk(test) if isinstance(n, ast.Name)]
        return bool(names) and all(n.id in self.constants for n in names) and not any(
            isinstance(n, (ast.Call, ast.Subscript, ast.Attribute)) for n in ast.walk(test))

    def under(self, ctx, test_tags, guard, body):
        saved = (ctx.control, ctx.guarded)
        ctx.control = ctx.control | object_tags(test_tags)
        ctx.guarded = ctx.guarded or guard
        self.block(body, ctx)
        ctx.control, ctx.guarded = saved

    def statement(self, node, ctx):
        if isinstance(node, ast.Assign):
            tags = self.expr(node.value, ctx) | ctx.control
            for target in node.targets:
                self.assign(target, tags, node.value, ctx)
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            self.assign(node.target, self.expr(node.value, ctx) | ctx.control, node.value, ctx)
        elif isinstance(node, ast.AugAssign):
            old = self.expr(node.target, ctx) if isinstance(node.target, ast.Name) else NONE
            tags = self.binop(node, node.op, old, self.expr(node.value, ctx)) | ctx.control
            self.assign(node.target, tags | old, node.value, ctx)
        elif isinstance(node, ast.Return):
            if node.value is not None:
                ctx.returns.add(self.expr(node.value, ctx) | ctx.control)
        elif isinstance(node, (ast.If, ast.While)):
            tags = self.expr(node.test, ctx)
            guard = self.guards(node.test, ctx, tags)
            if object_tags(tags) and node.body:
                self.branches.append((ctx.function, node.lineno, node.body[0].lineno,
                                      self.text(node.test)))
            switched = ctx.switched
            ctx.switched = switched or self.is_setting(node.test)
            self.under(ctx, tags, guard, node.body)
            self.under(ctx, tags, guard, node.orelse)
            ctx.switched = switched
            if guard and ends_flow(node.body):
                ctx.guarded = True
        elif isinstance(node, (ast.For, ast.AsyncFor)):
            tags = self.expr(node.iter, ctx)
            self.assign(node.target, self.element(tags), node.iter, ctx)
            safe = bool(object_tags(tags) & {"count"}) or any(
                t.startswith("list:") for t in tags)
            self.under(ctx, NONE, safe, node.body)
            self.block(node.orelse, ctx)
        elif isinstance(node, ast.Try):
            catches = any(self.catches(h) for h in node.handlers)
            self.under(ctx, NONE, catches, node.body)
            for handler in node.handlers:
                self.block(handler.body, ctx)
            self.block(node.orelse, ctx)
            self.block(node.finalbody, ctx)
        elif isinstance(node, ast.With):
            for item in node.items:
                self.expr(item.context_expr, ctx)
            self.block(node.body, ctx)
        elif isinstance(node, ast.Expr):
            self.expr(node.value, ctx)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.Import, ast.ImportFrom)):
            pass
        else:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.expr):
                    self.expr(child, ctx)

    def catches(self, handler):
        if handler.type is None:
            return True
        names = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
        return any(dotted(n) in GUARDING_EXCEPTIONS for n in names)

    def assign(self, target, tags, value, ctx):
        if isinstance(target, ast.Name):
            ctx.env[target.id] = tags
            conditional = bool(object_tags(ctx.control)) or any(
                isinstance(n, ast.IfExp)
                or (isinstance(n, ast.Call) and dotted(n.func) in ("min", "max"))
                for n in ast.walk(value))
            # A count of objects (`n = min(len(a), len(b))`) is bookkeeping, not a term.
            # Code a setting switches off says nothing about the object keys either.
            if object_tags(tags) - {"count"} and conditional and not ctx.switched:
                self.terms.setdefault((ctx.function, target.id), set()).add(target.lineno)
        elif isinstance(target, (ast.Tuple, ast.List)):
            for i, element in enumerate(target.elts):
                if "closest" in tags and len(target.elts) == 2:
                    slot = frozenset(("prev",) if i == 0 else ("next",))
                    if i == 0 and not (isinstance(element, ast.Name) and element.id == "_"):
                        self.used.add("prev")
                    if i == 1:
                        self.used.add("next")
                    self.assign(element, (tags - {"closest"}) | slot, value, ctx)
                else:
                    self.assign(element, self.element(tags), value, ctx)
        elif isinstance(target, ast.Starred):
            self.assign(target.value, tags, value, ctx)
        else:
            self.expr(target, ctx)

    def element(self, tags):
        """What an element of a value with `tags` is."""
        out = set()
        for tag in tags:
            if tag.startswith("list:"):
                out.add("elem:" + tag[5:])
            elif tag == "closest":
                out.add("index")
            elif tag != "params":
                out.add(tag)
        return frozenset(out)

    def guards(self, test, ctx, tags):
        """Whether a test (whose value has `tags`) makes indexing the object lists safe: their
        length or their truth."""
        if "count" in tags:
            return True
        operands = [test]
        while operands:
            node = operands.pop()
            if isinstance(node, ast.BoolOp):
                operands.extend(node.values)
            elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
                operands.append(node.operand)
            elif any(t.startswith("list:") for t in self.expr(node, ctx)):
                return True
        return False

    # Expressions.

    def expr(self, node, ctx):
        if node is None:
            return NONE
        if isinstance(node, ast.Name):
            return ctx.env.get(node.id, NONE)
        if isinstance(node, ast.Subscript):
            return self.subscript(node, ctx)
        if isinstance(node, ast.Call):
            return self.call(node, ctx)
        if isinstance(node, ast.BinOp):
            return self.binop(node, node.op, self.expr(node.left, ctx), self.expr(node.right, ctx))
        if isinstance(node, ast.Compare):
            return self.compare(node, ctx)
        if isinstance(node, ast.IfExp):
            test = self.expr(node.test, ctx)
            guard = self.guards(node.test, ctx, test)
            saved = ctx.guarded
            ctx.guarded = ctx.guarded or guard
            body = self.expr(node.body, ctx)
            ctx.guarded = saved
            return body | self.expr(node.orelse, ctx) | object_tags(test)
        if isinstance(node, ast.BoolOp):
            out = NONE
            saved = ctx.guarded
            for value in node.values:
                tags = self.expr(value, ctx)
                out = out | tags
                if isinstance(node.op, ast.And) and self.guards(value, ctx, tags):
                    ctx.guarded = True
            ctx.guarded = saved
            return out
        if isinstance(node, (ast.ListComp, ast.SetComp, ast.GeneratorExp, ast.DictComp)):
            return self.comprehension(node, ctx)
        if isinstance(node, ast.Lambda):
            return NONE
        if isinstance(node, ast.NamedExpr):
            tags = self.expr(node.value, ctx)
            self.assign(node.target, tags, node.value, ctx)
            return tags
        out = NONE
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.expr):
                out = out | self.expr(child, ctx)
        return out

    def comprehension(self, node, ctx):
        saved_env, saved_guard = ctx.env, ctx.guarded
        ctx.env = dict(ctx.env)
        for generator in node.generators:
            tags = self.expr(generator.iter, ctx)
            self.assign(generator.target, self.element(tags), generator.iter, ctx)
            if "count" in tags or any(t.startswith("list:") for t in tags):
                ctx.guarded = True
            for test in generator.ifs:
                self.expr(test, ctx)
        if isinstance(node, ast.DictComp):
            out = self.expr(node.key, ctx) | self.expr(node.value, ctx)
        else:
            out = self.expr(node.elt, ctx)
        ctx.env, ctx.guarded = saved_env, saved_guard
        return out

    def subscript(self, node, ctx):
        value = self.expr(node.value, ctx)
        key = node.slice
        if "params" in value and isinstance(key, ast.Constant) and isinstance(key.value, str):
            self.read(node, key.value, via_get=False, default=True)
            return key_tags(key.value)
        index = self.expr(key, ctx)
        if isinstance(key, ast.Slice):
            return value | object_tags(index)
        if "closest" in value:
            slot = key.value if isinstance(key, ast.Constant) else None
            if slot == 0:
                self.used.add("prev")
                return (value - {"closest"}) | {"prev"}
            if slot == 1:
                self.used.add("next")
                return (value - {"closest"}) | {"next"}
            return (value - {"closest"}) | {"index"}
        lists = [t[5:] for t in value if t.startswith("list:")]
        if lists:
            if not ctx.guarded:
                self.flag(node, "unguarded object index", "OBJECTS.md §6, §11.6", (
                    f"{self.text(node)} indexes {lists[0]} without checking that it has "
                    "objects: in a time trial the object lists are empty and closest_objects "
                    "is [0, 0], so this raises IndexError. Check len(params.get"
                    f"('{lists[0]}', [])) first."), subject=ctx.function)
            if "prev" in index:
                self.prev_lines.append(node)
            if "next" in index:
                self.used.add("next")
        return self.element(value) | object_tags(index)

    def read(self, node, key, via_get, default):
        if key in OBJECT_LISTS or key in ("closest_objects", "object_in_camera"):
            self.reads_objects = True
        if key == "object_in_camera":
            self.flag(node, "object_in_camera", "OBJECTS.md §8.2, §11.7", (
                "object_in_camera does not say whether the next object is in view: the "
                "simulator looks the next object up in a list that starts with the car itself, "
                "so it reports the object before the next one, usually the one just passed, and "
                "it is almost always False (12 of 886 positions on re:Invent 2018, against 692 "
                "where the next box is in view). Use the next object's gap and lane instead."))
        if key in NOT_IN_VALIDATOR and not via_get:
            self.flag(node, "missing .get", "DEEPRACER.md §7", (
                f"params['{key}'] raises KeyError in DeepRacer-on-AWS's validator, whose test "
                f"input has no {key}: the file is refused. Read it with params.get('{key}', "
                "default)."))
        elif key in NOT_IN_VALIDATOR and not default:
            self.flag(node, "missing .get", "DEEPRACER.md §7", (
                f"params.get('{key}') is None in DeepRacer-on-AWS's validator, whose test input "
                f"has no {key}: arithmetic on it raises TypeError there. Give a default."))

    def call(self, node, ctx):
        name = dotted(node.func)
        args = [self.expr(a, ctx) for a in node.args]
        for keyword in node.keywords:
            args.append(self.expr(keyword.value, ctx))
        if isinstance(node.func, ast.Attribute) and node.func.attr == "get":
            owner = self.expr(node.func.value, ctx)
            first = node.args[0] if node.args else None
            if ("params" in owner and isinstance(first, ast.Constant)
                    and isinstance(first.value, str)):
                has_default = len(node.args) > 1 or bool(node.keywords)
                self.read(node, first.value, via_get=True, default=has_default)
                return key_tags(first.value) | (args[1] if len(args) > 1 else NONE)
        if name == "len":
            tags = args[0] if args else NONE
            if any(t.startswith("list:") for t in tags):
                return frozenset(("count",))
            return object_tags(tags) - {"closest"}
        last = (name or "").split(".")[-1]
        if last in ("radians", "deg2rad") and args and HEADING in args[0]:
            self.flag(node, "objects_heading in radians", "OBJECTS.md §6, §11.3", (
                f"{self.text(node)} converts objects_heading to radians, but it is in radians "
                "already (in (-pi, pi], and 0.0 for boxes); params['heading'], the car's, is "
                "the one in degrees."))
        if last in ("degrees", "rad2deg") and args:
            return args[0] - {HEADING} | {"objdeg"}
        if name in ("isinstance", "json.dumps") and args and args[0] & (INDEX_TAGS | {"closest"}):
            self.flag(node, "closest_objects are numpy ints", "OBJECTS.md §6 (types), §11.17", (
                f"{self.text(node)}: the simulator's closest_objects holds numpy.int64 values, "
                "not Python ints, so isinstance(i, int) is False and json.dumps raises; index "
                "with them directly, or convert with int(i)."))
        if name in ("min", "max", "sum", "sorted") and len(node.args) == 1:
            return self.element(args[0])
        if name in self.functions and isinstance(node.func, ast.Name):
            return self.function(self.functions[name], args, ctx.guarded)
        out = self.expr(node.func, ctx) if isinstance(node.func, ast.Attribute) else NONE
        for tags in args:
            out = out | tags
        return out - {"params"}

    def binop(self, node, op, left, right):
        both = left | right
        if isinstance(op, (ast.Sub, ast.Add)):
            for one, other in ((left, right), (right, left)):
                if DISTANCE in one and "projection" in other:
                    return (both - {DISTANCE, "projection"}) | {"gap"}
                if DISTANCE in one and ("progress" in other or "track_length" in other):
                    self.flag(node, "objects_distance against progress", "OBJECTS.md §2.5, §11.2", (
                        f"{self.text(node)} measures objects_distance against progress, but "
                        "they start from different points: objects_distance from waypoint 0, "
                        "progress from where the episode started (a different point in every "
                        "episode of a training), and progress follows the front point. Use "
                        "(objects_distance[i] - params.get('projection_distance', 0.0)) % "
                        "track_length."))
                    return (both - {DISTANCE}) | {"gap"}
                if HEADING in one and "heading" in other:
                    self.flag(node, "objects_heading in radians", "OBJECTS.md §6, §11.3", (
                        f"{self.text(node)} mixes objects_heading, in radians, with the car's "
                        "heading, in degrees: convert one of them (math.degrees)."))
            if DISTANCE in left and DISTANCE in right:
                return (both - {DISTANCE}) | {"spacing"}
        return both

    def compare(self, node, ctx):
        operands = [node.left] + list(node.comparators)
        tags = [self.expr(o, ctx) for o in operands]
        for i, op in enumerate(node.ops):
            a, b = (operands[i], tags[i]), (operands[i + 1], tags[i + 1])
            for (one_node, one), (other_node, other) in ((a, b), (b, a)):
                if (isinstance(op, (ast.Is, ast.IsNot, ast.Eq, ast.NotEq))
                        and isinstance(one_node, ast.Call) and dotted(one_node.func) == "type"
                        and one & (INDEX_TAGS | {"closest"})):
                    self.flag(node, "closest_objects are numpy ints",
                              "OBJECTS.md §6 (types), §11.17", (
                                  f"{self.text(node)}: the simulator's closest_objects holds "
                                  "numpy.int64 values, so their type is never int."))
                if isinstance(op, (ast.Lt, ast.LtE, ast.Gt, ast.GtE)):
                    if DISTANCE in one and not other & {"projection", "progress",
                                                        "track_length", DISTANCE, "gap"}:
                        self.flag(node, "objects_distance is not a distance",
                                  "OBJECTS.md §6, §10, §11.1", (
                                      f"{self.text(node)} compares {self.text(one_node)} "
                                      "as if it were the distance from the car, but an entry "
                                      "of objects_distance is the object's position "
                                      "along the track, in metres from waypoint 0, whatever "
                                      "the car does. The gap ahead along the track is "
                                      "(objects_distance[i] - params.get('projection_distance',"
                                      " 0.0)) % track_length; the straight-line distance is "
                                      "math.dist((x, y), objects_location[i])."),
                                  subject=(ctx.function, self.text(one_node)))
                    if DISTANCE in one and other & {"progress", "track_length"}:
                        self.binop(node, ast.Sub(), one, other)
                if HEADING in one and ("heading" in other or self.degrees(other_node)):
                    self.flag(node, "objects_heading in radians", "OBJECTS.md §6, §11.3", (
                        f"{self.text(node)} compares objects_heading with degrees, but it is "
                        "in radians (in (-pi, pi], and 0.0 for boxes)."))
        return frozenset().union(*tags)

    def degrees(self, node):
        value = number(node)
        return value is not None and abs(value) > 6.3


def read_file(code, file_name):
    """The static findings and what the run needs of the reading, or None for a file that does
    not parse or has no reward_function (the validator's other checks say so)."""
    try:
        tree = ast.parse(code, file_name)
    except SyntaxError:
        return None
    reading = Reading(tree)
    entry = reading.functions.get("reward_function")
    if entry is None:
        return None
    reading.function(entry, [frozenset(("params",))], False)
    if reading.prev_lines and "next" not in reading.used:
        for node in reading.prev_lines:
            reading.flag(node, "closest_objects is not the nearest",
                         "OBJECTS.md §6 (closest_objects), §11.5", (
                             f"{reading.text(node)} takes closest_objects[0] as the nearest "
                             "object, but closest_objects is [prev, next]: the objects either "
                             "side of the car along the centre line, wrapping at the start "
                             "line. [0] is the one behind the car, and neither is the "
                             "nearest in a straight line. Use closest_objects[1] for the "
                             "object ahead."))
    return reading


class Watch:
    """A tracer over the file's frames: the lines that ran, and the terms' values at each
    return of their function."""

    def __init__(self, file_name, terms):
        self.file_name = file_name
        self.ran = set()
        self.values = {}
        self.by_function = {}
        for (function, name) in terms:
            self.by_function.setdefault(function, []).append(name)

    def trace(self, frame, event, arg):
        if frame.f_code.co_filename != self.file_name:
            return None
        return self.local

    def local(self, frame, event, arg):
        if event == "line":
            self.ran.add(frame.f_lineno)
        elif event == "return":
            function = frame.f_code.co_name
            for name in self.by_function.get(function, ()):
                if name in frame.f_locals:
                    value = scalar(frame.f_locals[name])
                    if value is not None:
                        self.values.setdefault((function, name), {}).setdefault(value, 0)
                        self.values[(function, name)][value] += 1
        return self.local


def scalar(value):
    if isinstance(value, bool):
        return float(value)
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return number if number == number else None


def user_line(error, file_name):
    tb = error.__traceback__
    line = None
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == file_name:
            line = tb.tb_lineno
        tb = tb.tb_next
    return line or 0


def prepared(params, waypoints, numpy):
    params = dict(params)
    params["waypoints"] = waypoints
    if numpy is not None:
        params["closest_objects"] = [numpy.int64(i) for i in params["closest_objects"]]
    return params


def run_layout(request, reading, findings, alive):
    """Call the file at every position of the layout and on a time trial; add what never fires
    and what raises."""
    file_name = request["file"]
    try:
        import numpy
    except ImportError:
        numpy = None
    module = type(sys)("customer_reward_function")
    module.__file__ = file_name
    printed_to = sys.stdout
    sys.stdout = sys.stderr
    try:
        try:
            exec(compile(request["code"], file_name, "exec"), module.__dict__)
        except BaseException:  # noqa: B902 - the validator's own checks report it
            return
        function = getattr(module, "reward_function", None)
        if not callable(function):
            return
        time_trial = request.get("time_trial")
        if time_trial is not None and reading.reads_objects:
            try:
                function(prepared(time_trial, [], numpy))
            except BaseException as error:  # noqa: B902
                line = user_line(error, file_name)
                said = f"{type(error).__name__}: {error}"
                unguarded = [f for f in findings if f["rule"] == "unguarded object index"]
                if unguarded:
                    unguarded[0]["message"] += (
                        f" Run on a time trial's params, the file does raise {said} at line "
                        f"{line}.")
                else:
                    findings.append({"line": line, "rule": "raises on a time trial",
                                     "section": "OBJECTS.md §6, §11.6", "also": [], "message": (
                                         f"On a time trial's params (closest_objects [0, 0], "
                                         f"empty object lists) the file raises {said}. A "
                                         "DeepRacer job stops on it.")})
        layout = request["layout"]
        watch = Watch(file_name, reading.terms)
        calls = 0
        raised = {}
        for track in layout["tracks"]:
            waypoints = [tuple(w) for w in track["waypoints"]]
            for case in track["cases"]:
                params = prepared(case["params"], list(waypoints), numpy)
                sys.settrace(watch.trace)
                try:
                    function(params)
                except BaseException as error:  # noqa: B902
                    name = type(error).__name__
                    if name not in raised:
                        raised[name] = (error, case["at"], track["track"])
                finally:
                    sys.settrace(None)
                calls += 1
                if alive is not None:
                    alive()
    finally:
        sys.stdout = printed_to
    for name, (error, at, track) in raised.items():
        findings.append({"line": user_line(error, file_name), "rule": "raises with objects",
                         "section": "OBJECTS.md §6", "also": [], "message": (
                             f"With {layout['label']} the file raises {name}: {error} "
                             f"({track}, {at}).")})
    if raised:
        # What a call raised is the finding; the values of its terms say nothing more.
        return
    never = []
    hint = ""
    if any(f["rule"] == "objects_distance is not a distance" for f in findings):
        hint = (" Here the threshold is on objects_distance, the box's position along the "
                "track, as in the AWS sample's avoid term: no default box is that close to the "
                "start line.")
    for (function, name), lines in sorted(reading.terms.items(), key=lambda t: min(t[1])):
        values = watch.values.get((function, name))
        if not values or len(values) != 1:
            continue
        (value, seen), = values.items()
        if seen != calls:
            continue
        silent = sorted(first for (f, _, first, _) in reading.branches
                        if f == function and first not in watch.ran
                        and min(lines) <= first <= max(lines) + 1)
        detail = ""
        if silent:
            shown = ", ".join(str(line) for line in silent)
            detail = f"; the lines that change it ({shown}) never ran"
        never.append((min(lines), (
            f"The term {name} never fires: it is computed from the object keys, and it was "
            f"{value!r} at all {calls:,} positions of {layout['label']}{detail}. A term that "
            f"never changes teaches nothing.{hint}")))
    for line, message in never:
        findings.append({"line": line, "rule": "term never fires", "section": "OBJECTS.md §10",
                         "also": [], "message": message})


def finished(finding):
    """A finding as the worker answers it: its other lines said in its message."""
    also = finding.pop("also", [])
    if also:
        lines = ", ".join(str(line) for line in also)
        finding["message"] += f" The same at line{'s' if len(also) > 1 else ''} {lines}."
    return finding


def check_object_keys(request, alive=None):
    """The worker's "objects" request: the findings on a file's text (`alive` is called after
    every call of the file)."""
    try:
        reading = read_file(request["code"], request["file"])
        if reading is None:
            return {"ok": True, "findings": [], "reads_objects": False}
        findings = list(reading.findings.values())
        if reading.reads_objects and request.get("layout") is not None:
            run_layout(request, reading, findings, alive)
        findings = [finished(f) for f in sorted(findings, key=lambda f: (f["line"], f["rule"]))]
    except Exception as error:  # noqa: B902 - a fault of the checker, not of the file
        return {"ok": False, "failure": {
            "kind": "runtime", "message": f"the object-key checker failed: {error!r}",
            "traceback": "", "line": None}}
    return {"ok": True, "findings": findings, "reads_objects": reading.reads_objects}
