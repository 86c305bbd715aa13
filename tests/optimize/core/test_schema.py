"""The problem-file schema: every kind of bad input is one line naming the file and the key."""

from pathlib import Path

import pytest

from exoopt.optimize.core.schema import ProblemError, load_problem

PROBLEMS = Path(__file__).parents[3] / "problems"

GOOD = """
design = [71.5, 32.3, 63.8, 71.1, -25.7]
mode = 2
[bounds]
a1 = [20, 160]
[objective]
maximize = "rom"
"""


def write(tmp_path, text):
    f = tmp_path / "p.toml"
    f.write_text(text)
    return f


def test_good_file(tmp_path):
    spec = load_problem(write(tmp_path, GOOD))
    assert spec.mechanism == "exo"
    assert spec.bounds == {"a1": (20.0, 160.0)}
    assert spec.objective == {"sense": "maximize", "terms": ["rom"]}


@pytest.mark.parametrize(
    "text, needle",
    [
        ("colour = 1\n", "unknown key 'colour'"),
        ("[colours]\nred = 1\n", "unknown key 'colours'"),
        ("mode = '2'\n", "mode = '2' must be an integer"),
        ("mode = 3\n", "mode = 3 must be 1 or 2"),
        ("eps = 1.5\n", "eps = 1.5 must be in [0, 1]"),
        ("design = [1, 2]\n", "design = [1, 2] must be a list of 5 numbers"),
        ("[bounds]\na1 = [100, 50]\n", "bounds.a1: lower bound 100 is above the upper bound 50"),
        ("[bounds]\na1 = [10, 190]\n", "bounds.a1 = [10, 190] is outside the valid range [0, 180]"),
        ("[bounds]\nr1 = [200, 300]\n", "bounds.r1: unknown variable 'r1'"),
        ("[bounds]\na1 = 'x'\n", "bounds.a1 = 'x' must be a list of 2 numbers"),
        ("[objective]\nmaximize = 'speed'\n", "objective.maximize = 'speed' is not one of rom"),
        ("[objective]\nminimize = 'a1 + b7'\n", "unknown variable 'b7'"),
        ("[objective]\nminimize = '__import__(1)'\n", "only sin, cos, sqrt, abs may be called"),
        ("[objective]\nmaximize = ['rom', 'eps']\n", "needs eps in [bounds]"),
        ("[objective]\nmaximize = 'rom'\nminimize = 'a1'\n", "exactly one of maximize or minimize"),
        ("[require]\nreach = 100\n", "require.reach: unknown requirement"),
        ("[require]\nreached_percent = 120\n", "require.reached_percent = 120 must be in (0, 100]"),
        ("[optimizer]\nmethod = 'annealing'\n", "optimizer.method = 'annealing' is not one of"),
        ("[optimizer]\npopulation = 2\n", "optimizer.population = 2 must be at least 4"),
        ("[optimizer]\nrefine = 1\n", "optimizer.refine = 1 must be true or false"),
        ("[optimizer]\ncolour = 1\n", "optimizer.colour: unknown key"),
        ("constraints = ['nocolon']\n", "constraints entry 'nocolon' must read"),
        ("layout = '3-3'\nmode = 2\n", "unknown key 'mode' (a exoskeleton option)"),
    ],
)
def test_bad_files(tmp_path, text, needle):
    f = write(tmp_path, text)
    with pytest.raises(ProblemError) as e:
        load_problem(f)
    msg = str(e.value)
    assert needle in msg
    assert str(f) in msg and "\n" not in msg


def test_not_toml_and_missing(tmp_path):
    with pytest.raises(ProblemError, match="not valid TOML"):
        load_problem(write(tmp_path, "design = [1, 2\n"))
    with pytest.raises(ProblemError, match="cannot read problem file"):
        load_problem(tmp_path / "nope.toml")


def test_cable_file_and_keys_with_dashes(tmp_path):
    spec = load_problem(
        write(tmp_path, "layout = '3-3'\narm-mass = 2.0\n[bounds]\nr1 = [200, 400]\n[objective]\nmaximize = 'wfi'\n")
    )
    assert spec.mechanism == "cable" and spec.options["arm_mass"] == 2.0


@pytest.mark.parametrize("path", sorted(PROBLEMS.glob("*.toml")), ids=lambda p: p.name)
def test_shipped_files_validate(path):
    import tomllib

    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    spec = load_problem(path)
    # what the file says is what the spec holds: its bounds, objective and requirements
    assert spec.mechanism == ("cable" if path.name.startswith("seed001") else "exo")  # Mustafa et al.'s are cable
    assert {k.replace("-", "_") for k in raw.get("bounds", {})} == set(spec.bounds)
    for name, (lo, hi) in spec.bounds.items():
        assert lo <= hi and [lo, hi] == [float(v) for v in raw["bounds"][name]]
    assert set(spec.require) == {k.replace("-", "_") for k in raw.get("require", {})}
    if "objective" in raw:
        assert spec.objective["sense"] in raw["objective"] and spec.objective["sense"] in ("maximize", "minimize")
    assert spec.description == raw.get("description", spec.description)


# --- generated from the schema itself: every number key and every bound, at and beyond its edges


def _mechanisms():
    import exoopt.optimize  # noqa: F401  (registers the mechanisms)
    from exoopt.optimize.core.schema import MECHANISMS

    return MECHANISMS


def _bound_cases():
    for mech, schema in _mechanisms().items():
        for name, (vlo, vhi) in {**schema.variables, **schema.extra_variables}.items():
            yield mech, name, vlo, vhi


@pytest.mark.parametrize(("mech", "name", "vlo", "vhi"), list(_bound_cases()))
def test_bounds_at_the_valid_edges_pass_and_just_beyond_fail(mech, name, vlo, vhi):
    from exoopt.optimize.core.schema import validate

    raw = {"mechanism": mech}
    assert validate({**raw, "bounds": {name: [vlo, vhi]}}).bounds == {name: (vlo, vhi)}
    assert validate({**raw, "bounds": {name: [vlo, vlo]}}).bounds == {name: (vlo, vlo)}
    step = 1e-9 * max(1.0, abs(vlo), abs(vhi))
    for lo, hi in ((vlo - step, vhi), (vlo, vhi + step)):
        with pytest.raises(ProblemError, match=rf"bounds\.{name} = .* is outside the valid range"):
            validate({**raw, "bounds": {name: [lo, hi]}})
    for bad in (float("nan"), float("inf"), float("-inf")):
        for pair in ([bad, vhi], [vlo, bad]):
            with pytest.raises(ProblemError, match=rf"bounds\.{name} = .* must be (finite|a list of 2 finite)"):
                validate({**raw, "bounds": {name: pair}})


def _number_keys():
    for mech, schema in _mechanisms().items():
        for key, kind in schema.options.items():
            if kind == "number" or (isinstance(kind, tuple) and kind[0] == "list"):
                yield mech, key, kind


@pytest.mark.parametrize(("mech", "key", "kind"), list(_number_keys()))
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")])
def test_a_non_finite_number_anywhere_is_one_clean_error(mech, key, kind, bad):
    from exoopt.optimize.core.schema import validate

    value = bad if kind == "number" else [1.0] * (kind[1] - 1) + [bad]
    with pytest.raises(ProblemError) as err:
        validate({"mechanism": mech, key: value})
    msg = str(err.value)
    assert "\n" not in msg and key in msg and "finite" in msg, msg


@pytest.mark.parametrize("text", ["design = [nan, 1, 2, 3, 4]\n", "eps = inf\n", "[bounds]\na1 = [nan, 160]\n"])
def test_toml_nan_and_inf_literals_are_refused(tmp_path, text):
    with pytest.raises(ProblemError, match="finite"):
        load_problem(write(tmp_path, text))


#: Per kind of key: values of the wrong type and the message each must give, and a good value.
_WRONG = {
    "number": ([("1.5", "must be a number"), (True, "must be a number"), ([1.0], "must be a number")], 1.5),
    "int": ([(1.5, "must be an integer"), (False, "must be an integer"), ("3", "must be an integer")], 3),
    "str": ([(1, "must be a string"), (["a"], "must be a string")], None),
    "bool": ([(1, "must be true or false"), ("true", "must be true or false")], True),
    "check_population": (
        [
            (
                v,
                'must be a CSV file name ("wearers.csv") or a [population] table '
                '(model = "normative", n_wearers, seed, ages, sexes)',
            )
            for v in (1, True, ["w.csv"])
        ]
        + [("", "must name a population CSV file")],
        "w.csv",
    ),
}


def _typed_keys():
    for mech, schema in _mechanisms().items():
        for key, kind in schema.options.items():
            yield mech, key, kind


@pytest.mark.parametrize(("mech", "key", "kind"), list(_typed_keys()))
def test_every_option_of_the_wrong_type_gives_its_exact_message(mech, key, kind):
    """Generated from the registry: each model key, given a value of the wrong type, is refused with
    ``problem: KEY = VALUE must be ...``; a list key given a list of the wrong length or holding a
    string likewise."""
    from exoopt.optimize.core.schema import validate

    if isinstance(kind, tuple):
        n = kind[1]
        cases = [("x", "'x'", f"must be a list of {n} numbers")]
        cases.append(([1.0] * (n + 1), repr([1.0] * (n + 1)), f"must be a list of {n} numbers"))
        cases.append(([1.0] * (n - 1) + ["x"], "'x'", "must be a number"))  # the element is named
    else:
        cases = [(v, repr(v), what) for v, what in _WRONG[getattr(kind, "__name__", kind)][0]]
    for value, shown, what in cases:
        with pytest.raises(ProblemError) as err:
            validate({"mechanism": mech, key: value})
        assert str(err.value) == f"problem: {key} = {shown} {what}", str(err.value)


def test_a_table_where_a_value_is_expected_and_a_value_where_a_table_is():
    from exoopt.optimize.core.schema import validate

    with pytest.raises(ProblemError) as err:
        validate({"bounds": 3})
    assert str(err.value) == "problem: [bounds] must be a table"
    with pytest.raises(ProblemError) as err:
        validate({"bounds": {"a1": {"lo": 1}}})
    assert str(err.value) == "problem: bounds.a1 = {'lo': 1} must be a list of 2 numbers"


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"published": 3}, "problem: published = 3 must be a table"),
        ({"published": [1]}, "problem: published = [1] must be a table"),
        ({"description": 7}, "problem: description = 7 must be a string"),
    ],
)
def test_the_keys_every_mechanism_shares_are_typed(raw, message):
    from exoopt.optimize.core.schema import validate

    with pytest.raises(ProblemError) as err:
        validate(raw)
    assert str(err.value) == message
    assert validate({"published": {"rom_percent": 86.42}, "description": "x"}).mechanism == "exo"


# --- the spec's paths and the spelling of parametrised names


def test_paths_named_in_a_file_are_read_from_its_folder():
    from exoopt.optimize.core.schema import ProblemSpec

    spec = ProblemSpec(
        Path("/data/study/p.toml"),
        "cable",
        {"poses": "task.csv", "layout": "mine.JSON", "samples": 5000, "profile": "", "population": "/abs/pop.csv"},
    )
    assert spec.resolve("task.csv") == "/data/study/task.csv" and spec.resolve("/abs/x.csv") == "/abs/x.csv"
    # the files: named by a non-empty string; a layout only as a .json file (not a configuration's name)
    assert spec.input_files() == {
        "poses": "/data/study/task.csv",
        "layout": "/data/study/mine.JSON",
        "population": "/abs/pop.csv",
    }
    assert ProblemSpec(None, "cable", {"layout": "3-3", "samples": 0}).input_files() == {}


def test_parametrised_names_are_spelt_with_q():
    from exoopt.optimize.core.schema import parametrised

    assert parametrised("rom_quantile(0.1)") == "rom_quantile(q)"
    assert parametrised("f(g(0.1))") == "f(q)"  # everything after the first parenthesis is the argument
    assert parametrised("wmi") == "wmi"


# --- the objective, requirement and optimiser tables: edges and exact messages


_NAME_RULE = (
    "the module must be a plain dotted name of a file below the problem file's folder"
    ' ("my_constraints", "pkg.mod") and the function a name'
)


def _optimizer_keys():
    from exoopt.optimize.core.settings import OPTIMIZER_KEYS

    return list(OPTIMIZER_KEYS)


def _refusal(raw):
    from exoopt.optimize.core.schema import validate

    with pytest.raises(ProblemError) as err:
        validate(raw)
    return str(err.value)


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"objective": {"x-y": "rom", "x_y": "rom"}}, "problem: key 'x_y' is given twice"),
        ({"objective": {"best": "rom"}}, "problem: objective.best: unknown key (use maximize or minimize)"),
        ({"objective": {"minimize": 3}}, "problem: objective.minimize = 3 must be an expression string"),
        (
            {"objective": {"maximize": "reach"}},
            "problem: objective.maximize = 'reach' is not one of rom, rom_mean, rom_min, rom_quantile(q)",
        ),
        (
            {"mechanism": "cable", "objective": {"minimize": "peak_tension"}},
            'problem: objective.minimize = "peak_tension" needs a task: poses = "file.csv"',
        ),
        (
            {"require": {"reach": 50}},
            "problem: require.reach: unknown requirement (known: reached_percent, rom_mean, rom_min, rom_quantile(q))",
        ),
        ({"mechanism": "cable", "require": {"wmi": "high"}}, "problem: require.wmi = 'high' must be a number"),
        (
            {"mechanism": "cable", "require": {"min_stiffness": 0}},
            "problem: require.min_stiffness = 0 N m/rad must be positive",
        ),
        ({"mechanism": "cable", "require": {"wmi": 0}}, "problem: require.wmi = 0 must be in (0, 1]"),
        ({"mechanism": "cable", "require": {"wmi": 1.5}}, "problem: require.wmi = 1.5 must be in (0, 1]"),
        ({"mechanism": "cable", "require": {"gsci": 50}}, "problem: require.gsci = 50 must be in (0, 1]"),
        ({"require": {"rom_mean": 100.5}}, "problem: require.rom_mean = 100.5 must be in (0, 100]"),
        (
            {"optimizer": {"speed": 1}},
            "problem: optimizer.speed: unknown key (known: " + ", ".join(_optimizer_keys()) + ")",
        ),
        (
            {"optimizer": {"method": "anneal"}},
            "problem: optimizer.method = 'anneal' is not one of de, ga, multistart, grid, complex, nsga2",
        ),
        (
            {"objective": {"maximize": "rom"}, "optimizer": {"method": "nsga2"}},
            "problem: optimizer.method = 'nsga2': a Pareto objective takes nsga2 and only it takes nsga2",
        ),
        (
            {"objective": {"maximize": ["rom", "eps"]}, "bounds": {"eps": [0.0, 0.5]}, "optimizer": {"method": "de"}},
            "problem: optimizer.method = 'de': a Pareto objective takes nsga2 and only it takes nsga2",
        ),
        (
            {"optimizer": {"selection_samples": 1}},
            "problem: optimizer.selection_samples = 1 must be 0 (off) or at least 2",
        ),
        (
            {"optimizer": {"validation_samples": 1}},
            "problem: optimizer.validation_samples = 1 must be 0 (off) or at least 2",
        ),
        ({"optimizer": {"step": 0}}, "problem: optimizer.step = 0 must be positive"),
        ({"optimizer": {"step": -0.5}}, "problem: optimizer.step = -0.5 must be positive"),
    ],
)
def test_table_refusals_have_their_exact_message(raw, message):
    assert _refusal(raw) == message


def test_requirements_at_their_edges_are_kept():
    from exoopt.optimize.core.schema import validate

    # min_stiffness is any positive stiffness (N m/rad), the shares are in (0, 1], the percentages in (0, 100]
    task = {"mechanism": "cable", "poses": "task.csv", "arm_mass": 2.0}
    for req in ({"min_stiffness": 0.5, "wrench_feasible_percent": 100.0}, {"min_stiffness": 150.0}):
        assert validate({**task, "require": req}).require == req
    req = {"wmi": 1.0, "gsci": 0.001, "wfi": 0.5}
    assert validate({"mechanism": "cable", "require": req}).require == req
    assert validate({"require": {"reached_percent": 100}}).require == {"reached_percent": 100.0}
    pop = {"population": "wearers.csv"}
    assert validate({**pop, "require": {"rom_mean": 50, "rom_quantile(0.1)": 100}}).require == {
        "rom_mean": 50.0,
        "rom_quantile(0.1)": 100.0,
    }


def test_optimizer_limits_at_their_edges():
    from exoopt.optimize.core.schema import validate
    from exoopt.optimize.core.settings import OPTIMIZER_LIMITS

    for key, (lo, hi) in OPTIMIZER_LIMITS.items():
        for v in (lo, hi):
            if key in ("selection_samples", "validation_samples") and v == 1:
                continue
            assert validate({"optimizer": {key: v}}).optimizer == {key: v}
        assert _refusal({"optimizer": {key: lo - 1}}) == f"problem: optimizer.{key} = {lo - 1} must be at least {lo}"
        assert _refusal({"optimizer": {key: hi + 1}}) == f"problem: optimizer.{key} = {hi + 1} must be at most {hi:,}"
    # two selection samples are the fewest that compare; 0 is off
    for key in ("selection_samples", "validation_samples"):
        assert validate({"optimizer": {key: 2}}).optimizer == {key: 2}
        assert validate({"optimizer": {key: 0}}).optimizer == {key: 0}
    assert validate({"optimizer": {"step": 1e-6}}).optimizer == {"step": 1e-6}


def test_a_named_minimize_objective_of_a_task():
    from exoopt.optimize.core.schema import validate

    raw = {"mechanism": "cable", "poses": "task.csv", "arm_mass": 2.0, "objective": {"minimize": "peak_tension"}}
    spec = validate(raw)
    assert spec.objective == {"sense": "minimize", "terms": "peak_tension"}


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"arm-mass": 2.0, "arm_mass": 3.0}, "problem: key 'arm_mass' is given twice"),
        ({"mechanism": "robot"}, 'problem: mechanism = \'robot\' must be "exo" or "cable"'),
        (
            {"bounds": {"b1": [0, 1]}},
            "problem: bounds.b1: unknown variable 'b1' (known: a0x, a0y, a1, a2, a3, eps)",
        ),
        ({"population": {"sexes": "female"}}, "problem: population.sexes = 'female' must be a list of strings"),
        (
            {"population": {"sexes": ["female", 3]}},
            "problem: population.sexes = ['female', 3] must be a list of strings",
        ),
    ],
)
def test_top_level_refusals_have_their_exact_message(raw, message):
    assert _refusal(raw) == message


def test_the_mechanism_is_read_from_keys_spelt_either_way():
    from exoopt.optimize.core.schema import mechanism_of

    assert mechanism_of({"arm-mass": 2.0}) == "cable" and mechanism_of({"arm_mass": 2.0}) == "cable"
    assert mechanism_of({"mode": 2}) == "exo" and mechanism_of({}) == "exo"
    with pytest.raises(ProblemError) as err:
        mechanism_of({"mechanism": "robot"})
    assert str(err.value) == 'problem: mechanism = \'robot\' must be "exo" or "cable"'


def test_a_list_of_strings_is_kept_as_a_list():
    from exoopt.optimize.core.schema import validate

    pop = {"model": "normative", "n_wearers": 10, "seed": 1, "sexes": ["female"]}
    assert validate({"population": pop}).options["population"]["sexes"] == ["female"]


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        # a table first, an option after it: the option is checked all the same
        ({"bounds": {}, "mode": "two"}, "problem: mode = 'two' must be an integer"),
        ({"constraints": ["m:f"], "mode": "two"}, "problem: mode = 'two' must be an integer"),
        ({"mechanism": "cable", "constraints": ["m:f"]}, "problem: constraints = ... applies to the exoskeleton only"),
        ({"constraints": "mod:fn"}, "problem: constraints = 'mod:fn' must be a list of \"module:function\" strings"),
        ({"constraints": ["mod:"]}, "problem: constraints entry 'mod:' must read \"module:function\""),
        ({"constraints": ["my-mod:fn"]}, "problem: constraints entry 'my-mod:fn': " + _NAME_RULE),
        ({"constraints": ["mod:f-n"]}, "problem: constraints entry 'mod:f-n': " + _NAME_RULE),
        ({"published": {"wmi": "x"}}, "problem: published.wmi = 'x' must be a number"),
        ({"colour": 1}, "problem: unknown key 'colour'"),
        ({"mechanism": "exo", "layout": "3-3"}, "problem: unknown key 'layout' (a cable option)"),
        (
            {"mechanism": "cable", "poses": "t.csv", "arm_mass": 2.0, "require": {"wfi": 0.5}},
            "problem: require.wfi scores the workspace partition; a task of poses requires"
            " wrench_feasible_percent or min_stiffness",
        ),
    ],
)
def test_option_and_constraint_refusals_have_their_exact_message(raw, message):
    assert _refusal(raw) == message


def test_constraints_and_published_figures_are_kept(tmp_path):
    from exoopt.optimize.core.schema import validate

    spec = validate({"constraints": ["pkg.mod:fn", " a : b "], "published": {"wmi": 0.5}})
    assert spec.constraints == ["pkg.mod:fn", " a : b "] and spec.published == {"wmi": 0.5}
    # a file's messages name the file
    f = write(tmp_path, 'mechanism = "robot"\n')
    with pytest.raises(ProblemError) as err:
        load_problem(f)
    assert str(err.value) == f'problem file {str(f)!r}: mechanism = \'robot\' must be "exo" or "cable"'


def test_a_byte_order_mark_is_read_past_and_a_deep_file_refused(tmp_path):
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    assert load_problem(f).bounds == {"a1": (20.0, 160.0)}
    # 40 nested arrays: valid TOML, deeper than the 32 levels a problem file may have
    deep = write(tmp_path, "design = " + "[" * 40 + "]" * 40 + "\n")
    with pytest.raises(ProblemError) as err:
        load_problem(deep)
    assert str(err.value) == f"problem file {str(deep)!r} is nested more than 32 levels deep"


def test_register_mechanism_adds_its_schema(monkeypatch):
    from exoopt.optimize.core import schema as mod

    monkeypatch.setattr(mod, "MECHANISMS", dict(mod.MECHANISMS))
    toy = mod.MechanismSchema("toy", "a toy option", {"x": (0.0, 1.0)}, {}, (), (), (), ())
    assert mod.register_mechanism(toy) is toy
    assert mod.MECHANISMS["toy"] is toy and mod.mechanism_schema("toy") is toy


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"bounds": {"x-y": [0, 1], "x_y": [0, 1]}}, "problem: key 'bounds.x_y' is given twice"),
        ({"require": {"x-y": 1, "x_y": 1}}, "problem: key 'x_y' is given twice"),
        ({"optimizer": {"x-y": 1, "x_y": 1}}, "problem: key 'x_y' is given twice"),
        (
            {"objective": {"maximize": ["rom", "rom_mean"]}},
            "problem: objective.maximize = ['rom', 'rom_mean']: a Pareto front is ['rom', 'eps']",
        ),
    ],
)
def test_duplicate_keys_in_tables_and_unknown_fronts_have_their_exact_message(raw, message):
    assert _refusal(raw) == message


def test_a_file_too_large_for_memory_is_one_line(tmp_path, monkeypatch):
    import tomllib

    def no_memory(text):
        raise MemoryError

    monkeypatch.setattr(tomllib, "loads", no_memory)
    f = write(tmp_path, GOOD)
    with pytest.raises(ProblemError) as err:
        load_problem(f)
    assert str(err.value) == f"problem file {str(f)!r} is too large for the memory available"
