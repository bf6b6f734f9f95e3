"""The public API's rules: one name and one default per idea, options keyword-only, defaults stated and true.

Walks every public function, class and method of ``suspctl`` and
``suspctl.ride``. A default lives in one place (the signature, or the design
crate when the signature says ``None``) and the docstring states it; the
test reads each stated default and compares it with the value the code
uses: the signature's, or what the design crate resolves
(``_suspctl.defaults``, an option group's attribute, a model's ``params``).
"""

import inspect
import re

import numpy as np
import pytest
import suspctl
import suspctl.ride
from numpydoc.docscrape import ClassDoc, FunctionDoc
from suspctl import _suspctl
from suspctl._native import native

#: python-control's verbs keep python-control's positional forms (``dlqr(G, H, Q, R, N=None)``).
POSITIONAL_FORMS = {"dlqr"}
#: Names of one idea: the API may use one name of each group, not two.
SYNONYMS = [
    {"model", "car", "plant", "system"},
    {"horizon", "N", "n_horizon", "prediction_horizon"},
    {"seed", "rng", "random_state"},
    {"steps", "n_steps", "periods", "samples_count"},
    {"dtype", "float", "precision"},
    {"mode", "damper_mode"},
    {"progress", "callback", "verbose"},
    {"threads", "jobs", "n_jobs", "workers"},
    {"max_time", "timeout", "time_limit"},
    {"max_regions", "region_limit"},
    {"per_period", "k", "oversampling"},
    {"road_class", "iso_class", "roughness_class"},
    {"skip", "transient", "settle"},
    {"weights", "cost", "cost_weights"},
    {"observer", "estimator", "sensing"},
]
MODELS = (suspctl.QuarterCar2(), suspctl.QuarterCar4())
MODEL_CLASSES = (suspctl.QuarterCar4, suspctl.QuarterCar4Ride, suspctl.QuarterCar2)
OPTION_GROUPS = {
    suspctl.RideWeights: {},
    suspctl.RideObserver: {},
    suspctl.RideLqr: {},
    suspctl.RideOgs: {},
    suspctl.RideDvsc: {},
    suspctl.RideEmpc: {"horizon": 1},
}


def is_suspctl(obj):
    return getattr(obj, "__module__", "").startswith("suspctl")


def public_callables():
    """``(name, callable, owner class or None)`` of every public function, constructor and method."""
    seen = set()
    for module in (suspctl, suspctl.ride):
        for name in module.__all__:
            obj = getattr(module, name)
            if not callable(obj) or id(obj) in seen:
                continue
            seen.add(id(obj))
            if isinstance(obj, type):
                if issubclass(obj, (Exception, suspctl.Record)) or obj is suspctl.Simulation:
                    continue  # errors; records are their fields
                yield name, obj, None
                for attr, member in inspect.getmembers(obj, inspect.isfunction):
                    if not attr.startswith("_") and is_suspctl(member):
                        yield f"{name}.{attr}", member, obj
            elif is_suspctl(obj):
                yield name, obj, None


def parameters(fn):
    """The signature's parameters but ``self``."""
    return [p for p in inspect.signature(fn).parameters.values() if p.name not in ("self", "cls")]


CALLABLES = list(public_callables())


def test_the_walk_covers_the_api():
    names = {n for n, _, _ in CALLABLES}
    assert {"design_empc", "design_ride", "RideEmpc", "EmpcController.to_bytes", "compare", "front"} <= names
    assert len(CALLABLES) > 80, len(CALLABLES)


def test_options_are_keyword_only():
    loose = [
        f"{name}({p.name})"
        for name, fn, _ in CALLABLES
        if name not in POSITIONAL_FORMS
        for p in parameters(fn)
        if p.default is not p.empty and p.kind is not p.KEYWORD_ONLY
    ]
    assert not loose, loose


def test_one_name_one_kind_and_one_default_per_idea():
    # A name required in one call and an option in another is two roles; within a role, one kind.
    kinds, defaults = {}, {}
    for name, fn, _ in CALLABLES:
        if name in POSITIONAL_FORMS:
            continue
        for p in parameters(fn):
            role = "option" if p.default is not p.empty else "required"
            kinds.setdefault((p.name, role), set()).add(p.kind is p.KEYWORD_ONLY)
            if p.default is not p.empty:
                defaults.setdefault(p.name, {})[repr(p.default)] = name
    assert not {n: k for n, k in kinds.items() if len(k) > 1}, "a name both positional and keyword-only"
    assert not {n: d for n, d in defaults.items() if len(d) > 1}, "a name with two defaults"
    used = {n for n, _ in kinds}
    clashes = [sorted(group & used) for group in SYNONYMS if len(group & used) > 1]
    assert not clashes, clashes
    # Where the design crate resolves a None, one idea resolves to one value too.
    assert suspctl.RideEmpc(1).terminal == _suspctl.defaults(model=native(MODELS[1]))["design_empc"]["terminal"]


def test_ride_hands_out_only_its_own_names():
    assert all(not n.startswith("_") for n in suspctl.ride.__all__)
    assert not {"check_count", "check_model", "real_array", "finite_array"} & set(suspctl.ride.__all__)
    assert all(hasattr(suspctl.ride, n) for n in suspctl.ride.__all__)


# --- The stated defaults are the ones the code uses.

DEFAULT = re.compile(
    r"Default(?::\s*(?P<prose>\S)|\s+(?P<none>none)\b|\s+``(?P<a>[^`]+)``"
    r"(?:\s*\((?P<oa>\w+) order\)\s*or\s*``(?P<b>[^`]+)``\s*\((?P<ob>\w+) order\))?)"
)
AS_IN = re.compile(r"[Aa]s in ``([\w.]+)``")


def doc_params(fn, owner):
    """Each documented parameter's description, by name (``a, b : ...`` documents both)."""
    doc = ClassDoc(fn) if isinstance(fn, type) else FunctionDoc(fn)
    out = {}
    for p in doc["Parameters"]:
        for name in p.name.split(","):
            out[name.strip()] = " ".join(p.desc)
    return out


def resolve(ref, owner):
    """The callable a docstring's "as in ``ref``" points to."""
    head, _, tail = ref.partition(".")
    if tail:
        return getattr(getattr(suspctl, head), tail), getattr(suspctl, head)
    if owner is not None and hasattr(owner, ref):
        return getattr(owner, ref), owner
    return getattr(suspctl, ref), None


def stated(fn, owner, name, source=None, depth=0):
    """The parameter's stated default as ``(kind, value(s), source)``: ``value`` with the
    ``Default ``X``.`` text (per model order where it says so), ``none`` or ``prose``;
    "as in ``f``" follows to ``f``'s docs, and ``source`` names the call whose docs state it."""
    desc = doc_params(fn, owner).get(name)
    assert desc is not None, f"{fn.__qualname__}: parameter {name} is not documented"
    m = DEFAULT.search(desc)
    if m is None:
        ref = AS_IN.search(desc)
        assert ref and depth < 3, f"{fn.__qualname__}({name}): no 'Default ...' in {desc!r}"
        return stated(*resolve(ref.group(1), owner), name, ref.group(1).split(".")[-1], depth + 1)
    if m.group("none"):
        return "none", None, source
    if m.group("prose"):
        return "prose", None, source
    values = {"": m.group("a")}
    if m.group("b") is not None:
        values = {m.group("oa"): m.group("a"), m.group("ob"): m.group("b")}
    return "value", values, source


def literal(text):
    """A docstring's ``value`` as a Python value (``diag(...)`` a diagonal matrix, ``inf`` infinity)."""
    env = {"diag": lambda *v: np.diag(v), "inf": float("inf"), "np": np, "suspctl": suspctl}
    return eval(text, env)  # the package's own docstrings


def same(a, b):
    """Equal values: numbers to 1e-12, arrays entry by entry (a stated scalar stands for every entry)."""
    if isinstance(a, (str, bool)) or isinstance(b, (str, bool)) or a is None or b is None:
        return a == b
    if any(isinstance(v, (list, tuple)) and v and isinstance(v[0], str) for v in (a, b)):
        return list(a) == list(b)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape and a.ndim and b.ndim:
        return False
    return bool(np.all((a == b) | np.isclose(a, b, rtol=1e-12, atol=0)))


def used(name, fn, owner, param, model, source=None):
    """The value the code uses for ``param`` left out, as the design crate resolves it
    (for a default stated as in another call, that call's)."""
    cls = fn if isinstance(fn, type) else None
    if cls in MODEL_CLASSES:
        return cls().params[param]
    if cls in OPTION_GROUPS:
        return getattr(cls(**OPTION_GROUPS[cls]), param)
    key = (source or name.split(".")[-1]).replace("export_rust", "to_bytes").replace("online", "to_bytes")
    table = _suspctl.defaults(model=native(model))
    assert key in table and param in table[key], f"{name}({param}): the design crate's default is not read"
    value = table[key][param]
    return value.tolist() if isinstance(value, np.ndarray) else value


ORDER = {2: "2nd", 4: "4th"}


@pytest.mark.parametrize("name,fn,owner", CALLABLES, ids=[c[0] for c in CALLABLES])
def test_every_default_is_stated_and_is_the_one_the_code_uses(name, fn, owner):
    for p in parameters(fn):
        if p.default is p.empty:
            continue
        kind, values, source = stated(fn, owner, p.name)
        if p.default is not None:
            # The signature holds it: the docstring must state that very value.
            assert kind == "value", f"{name}({p.name}): default {p.default!r} not stated as ``value``"
            assert same(literal(values[""]), p.default), f"{name}({p.name}): states {values}, is {p.default!r}"
            continue
        if kind != "value":
            continue  # "Default: <what None means>" or "Default none"
        for model in MODELS:
            text = values.get(ORDER[model.order], values.get(""))
            assert text is not None, f"{name}({p.name}): no default stated for {ORDER[model.order]} order"
            got = used(name, fn, owner, p.name, model, source)
            assert same(literal(text), got), f"{name}({p.name}) on {type(model).__name__}: states {text}, uses {got!r}"


def test_the_default_check_fails_on_a_drift():
    # A docstring stating another value than the crate's is caught (the check is not vacuous).
    def fake(model, *, R=None):
        """Fake.

        Parameters
        ----------
        model : QuarterCar4
        R : float, optional
            Input weight. Default ``2.0``.
        """

    kind, values, _ = stated(fake, None, "R")
    assert kind == "value" and not same(literal(values[""]), used("design_ogs", fake, None, "R", MODELS[0]))
