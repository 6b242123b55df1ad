"""The risk register file: the shipped example, and every hostile input named by its path."""

from __future__ import annotations

import copy
import datetime as dt
from pathlib import Path
from typing import Any

import pytest
import yaml

from dra_report.catalog import load_catalog
from dra_report.errors import DraError, InputError, RegisterError
from dra_report.register import (
    PHASES,
    check_register_against,
    context_problems,
    load_register,
    parse_register,
)
from tests.conftest import EXAMPLE_SCENES, REPO
from tests.fuzz import mutations, run_cases

EXAMPLE_REGISTER = REPO / "examples" / "ur10_risk_register.yaml"


def example_scene_names() -> list[str]:
    return [
        yaml.safe_load((folder / "scene.yaml").read_text())["name"]
        for folder in sorted(EXAMPLE_SCENES.iterdir())
        if (folder / "scene.yaml").is_file()
    ]


@pytest.fixture(scope="module")
def example_data() -> dict[str, Any]:
    return yaml.safe_load(EXAMPLE_REGISTER.read_text())


@pytest.fixture
def write_register(tmp_path, example_data):
    """Write the example register after ``change(data)``; returns the file's path."""

    def write(change=None, raw: str | None = None) -> Path:
        path = tmp_path / "register.yaml"
        if raw is not None:
            path.write_text(raw)
            return path
        data = copy.deepcopy(example_data)
        if change is not None:
            change(data)
        path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
        return path

    return write


def problems_of(path: Path) -> dict[str, str]:
    with pytest.raises(RegisterError) as info:
        load_register(path)
    assert info.value.source == str(path)
    return {p.location: p.message for p in info.value.problems}


def task_index(data: dict, task_id: str) -> int:
    return next(i for i, t in enumerate(data["tasks"]) if t["id"] == task_id)


# --------------------------------------------------------------------------- the example


def test_example_loads_and_fits_the_six_example_scenes():
    names = example_scene_names()
    assert len(names) == 6
    register = load_register(EXAMPLE_REGISTER)
    check_register_against(register, names, load_catalog())
    assert context_problems(register, names) == []
    assert set(register.scene_names) == set(names)


def test_example_covers_every_phase_with_tasks_without_scenes():
    register = load_register(EXAMPLE_REGISTER)
    assert {t.phase for t in register.spec.tasks} == set(PHASES)
    no_scene = {t.phase for t in register.spec.tasks if not t.scenes}
    assert {"maintenance", "transport", "fault_finding"} <= no_scene


def test_example_sign_off_is_a_draft_with_empty_review_and_approval():
    sign = load_register(EXAMPLE_REGISTER).spec.sign_off
    assert sign.status == "draft"
    assert sign.prepared_by.name and isinstance(sign.prepared_by.date, dt.date)
    assert not sign.reviewed_by.name and not sign.approved_by.name


def test_example_ur_safety_functions_are_pl_d_category_3():
    register = load_register(EXAMPLE_REGISTER)
    for sf_id in ("SF-FORCE", "SF-SPEED", "SF-MOMENTUM"):
        sf = register.safety_function(sf_id)
        assert (sf.pl_achieved, sf.category) == ("d", "3")


def test_measures_for_respect_the_task_restriction():
    register = load_register(EXAMPLE_REGISTER)
    teach = {m.id for m in register.measures_for("T-TEACH", "HRC-CLAMP-HAND")}
    handover = {m.id for m in register.measures_for("T-HANDOVER", "HRC-CLAMP-HAND")}
    assert "M-09" in teach and "M-09" not in handover
    assert "M-01" in handover and "M-01" not in teach


# --------------------------------------------------------------------------- hostile inputs


def test_unknown_hazard_id_names_path_and_nearest(write_register):
    def change(d):
        d["tasks"][task_index(d, "T-HANDOVER")]["hazards"][0] = "HRC-IMPACT-HANDS"

    problems = problems_of(write_register(change))
    i = task_index(yaml.safe_load(EXAMPLE_REGISTER.read_text()), "T-HANDOVER")
    message = problems[f"tasks[{i}].hazards"]
    assert "unknown hazard id 'HRC-IMPACT-HANDS'" in message
    assert "did you mean 'HRC-IMPACT-HAND'" in message


def test_unknown_hazard_in_a_measure_is_reported_with_the_schema_errors(write_register):
    def change(d):
        d["measures"][0]["hazards"] = ["HRC-CLAMP-HEDA"]
        d["tasks"][0]["frequncy_per_hour"] = 1

    problems = problems_of(write_register(change))
    assert "HRC-CLAMP-HEAD" in problems["measures[0].hazards"]
    assert "tasks[0].frequncy_per_hour" in problems


def test_unknown_key_suggests_the_nearest(write_register):
    def change(d):
        task = d["tasks"][0]
        task["frequncy_per_hour"] = task.pop("frequency_per_hour")

    problems = problems_of(write_register(change))
    assert "did you mean 'frequency_per_hour'" in problems["tasks[0].frequncy_per_hour"]
    assert problems["tasks[0].frequency_per_hour"] == "required key is missing"


def test_unknown_top_level_key_suggests_the_nearest(write_register):
    def change(d):
        d["safety_function"] = d.pop("safety_functions")

    problems = problems_of(write_register(change))
    assert "did you mean 'safety_functions'" in problems["safety_function"]


def test_unknown_scene_names_the_task_path(write_register):
    def change(d):
        d["tasks"][task_index(d, "T-HANDOVER")]["scenes"][1] = "handover_non_dangerus"

    path = write_register(change)
    register = load_register(path)  # scene names are checked against a run, not at load
    with pytest.raises(RegisterError) as info:
        check_register_against(register, example_scene_names())
    assert info.value.source == str(path)
    (problem,) = info.value.problems
    i = task_index(yaml.safe_load(path.read_text()), "T-HANDOVER")
    assert problem.location == f"tasks[{i}].scenes[1]"
    assert "did you mean 'handover_non_dangerous'" in problem.message


def test_scene_not_given_to_the_run_is_an_error():
    register = load_register(EXAMPLE_REGISTER)
    names = [n for n in example_scene_names() if n != "coexistence_dangerous"]
    problems = context_problems(register, names)
    assert len(problems) == 1 and "coexistence_dangerous" in problems[0].message


@pytest.mark.parametrize("letter", ["f", "PL f", "dd", 4, ""])
def test_bad_pl_letter(write_register, letter):
    def change(d):
        d["safety_functions"][0]["pl_achieved"] = letter

    problems = problems_of(write_register(change))
    assert "safety_functions[0].pl_achieved" in problems
    assert "'a'" in problems["safety_functions[0].pl_achieved"]


@pytest.mark.parametrize(("written", "letter"), [("PL d", "d"), ("D", "d"), ("PLe", "e")])
def test_pl_letter_spellings(write_register, written, letter):
    def change(d):
        d["safety_functions"][0]["pl_achieved"] = written

    assert load_register(write_register(change)).spec.safety_functions[0].pl_achieved == letter


@pytest.mark.parametrize(("written", "ok"), [(3, True), ("Cat. 4", True), ("b", True), (5, False)])
def test_category(write_register, written, ok):
    def change(d):
        d["safety_functions"][0]["category"] = written

    path = write_register(change)
    if ok:
        assert load_register(path).spec.safety_functions[0].category in ("3", "4", "B")
    else:
        assert "safety_functions[0].category" in problems_of(path)


@pytest.mark.parametrize(
    ("section", "key", "value", "message"),
    [
        ("tasks", "frequency_per_hour", True, "must be a number, got True"),
        ("tasks", "frequency_per_hour", ".inf", "must be a number"),
        ("tasks", "frequency_per_hour", -1, "must be >= 0"),
        ("tasks", "unrestricted_speed_mps", "fast", "must be a number, got 'fast'"),
        ("tasks", "exposure_s", True, "must be a number, got True"),
        ("tasks", "hazards", {"a": 1}, "must be a list, got a mapping"),
    ],
)
def test_numbers_and_flags_are_not_coerced(write_register, section, key, value, message):
    def change(d):
        d[section][0][key] = value

    assert message in problems_of(write_register(change))[f"{section}[0].{key}"]


def test_unknown_safety_function_reference(write_register):
    def change(d):
        d["measures"][4]["safety_function"] = "SF-FORCE-LIMIT"

    problems = problems_of(write_register(change))
    message = problems["measures[4].safety_function"]
    assert "unknown safety function 'SF-FORCE-LIMIT'" in message
    assert "SF-FORCE" in message


@pytest.mark.parametrize("justification", [None, "", "   "])
def test_hand_estimate_needs_a_justification(write_register, justification):
    def change(d):
        if justification is None:
            del d["estimates"][0]["avoidance"]["justification"]
        else:
            d["estimates"][0]["avoidance"]["justification"] = justification

    problems = problems_of(write_register(change))
    where = "estimates[0].avoidance.justification"
    assert where in problems
    expected = "required key is missing" if justification is None else "must not be empty"
    assert problems[where] == expected


def test_hand_estimate_value_must_fit_its_parameter(write_register):
    def change(d):
        d["estimates"][0]["avoidance"]["value"] = "S2"

    assert "estimates[0].avoidance.value" in problems_of(write_register(change))


def test_estimate_for_a_hazard_the_task_does_not_list(write_register):
    def change(d):
        d["estimates"][0]["hazard"] = "HRC-IMPACT-LEG"

    message = problems_of(write_register(change))["estimates[0].hazard"]
    assert "hazard of task T-HANDOVER 'HRC-IMPACT-LEG'" in message


def test_estimate_setting_nothing_and_twice(write_register):
    def change(d):
        d["estimates"].append({"task": "T-TEACH", "hazard": "HRC-CLAMP-HAND"})

    problems = problems_of(write_register(change))
    where = f"estimates[{len(yaml.safe_load(EXAMPLE_REGISTER.read_text())['estimates'])}]"
    assert "sets none of" in problems[where] or "second estimate" in problems[where]


def test_duplicate_ids_and_unknown_person(write_register):
    def change(d):
        d["tasks"][1]["id"] = d["tasks"][0]["id"]
        d["tasks"][0]["persons"] = ["operater"]

    problems = problems_of(write_register(change))
    assert "duplicate id" in problems["tasks[1].id"]
    assert "did you mean 'operator'" in problems["tasks[0].persons[0]"]


def test_missing_phase_is_reported(write_register):
    def change(d):
        d["tasks"] = [t for t in d["tasks"] if t["phase"] != "decommissioning"]
        d["measures"][-2]["tasks"] = ["T-TRANSPORT", "T-INSTALL"]

    assert "decommissioning" in problems_of(write_register(change))["tasks"]


def test_measure_for_a_hazard_no_listed_task_has(write_register):
    def change(d):
        d["measures"][0]["hazards"] = ["HRC-IMPACT-LEG"]

    assert (
        "not a hazard of the listed tasks"
        in problems_of(write_register(change))["measures[0].hazards[0]"]
    )


@pytest.mark.parametrize("date", ["2026-13-01", "14.12.2026", 20261214, "2026-12-14 10:00:00"])
def test_sign_off_dates_must_be_iso_dates(write_register, date):
    def change(d):
        d["sign_off"]["prepared_by"]["date"] = date

    assert "sign_off.prepared_by.date" in problems_of(write_register(change))


def test_approved_needs_names_and_dates_in_order(write_register):
    def change(d):
        d["sign_off"]["status"] = "approved"
        d["sign_off"]["reviewed_by"].update(name="B. Reviewer", date="2026-12-01")

    problems = problems_of(write_register(change))
    assert "before prepared_by" in problems["sign_off.reviewed_by.date"]
    assert "required when the status is approved" in problems["sign_off.approved_by.name"]
    assert "sign_off.approved_by.date" in problems


def test_every_problem_is_collected(write_register):
    def change(d):
        d["safety_functions"][0]["pl_achieved"] = "x"
        d["tasks"][0]["hazards"] = ["HRC-NOPE"]
        d["estimates"][0]["avoidance"]["justification"] = ""
        d["limits"]["intended_use"] = " "

    problems = problems_of(write_register(change))
    assert {
        "safety_functions[0].pl_achieved",
        "tasks[0].hazards",
        "estimates[0].avoidance.justification",
        "limits.intended_use",
    } <= set(problems)


def test_duplicate_key_is_refused(write_register):
    text = EXAMPLE_REGISTER.read_text().replace(
        "  status: draft\n", "  status: draft\n  status: approved\n", 1
    )
    with pytest.raises(RegisterError) as info:
        load_register(write_register(raw=text))
    assert "duplicate key 'status'" in str(info.value)


@pytest.mark.parametrize(
    "raw",
    ["", "- a list\n", "schema_version: 2\n", "schema_version: 1\n", "tasks: [\n", "\xff"],
)
def test_broken_files_are_register_errors(write_register, raw):
    with pytest.raises(RegisterError):
        load_register(write_register(raw=raw))


def test_missing_file_is_a_register_error(tmp_path):
    with pytest.raises(RegisterError) as info:
        load_register(tmp_path / "nope.yaml")
    assert isinstance(info.value, InputError)


def test_parse_register_without_a_file(example_data):
    register = parse_register(copy.deepcopy(example_data))
    assert register.path is None
    assert register.task("T-HANDOVER").frequency_per_hour == 30


# --------------------------------------------------------------------------- fuzz


def _fuzz_case(tmp_path: Path, text: str, rng, i: int) -> None:
    """Load a mutated example register; if it loads, check it and assess it."""
    from dra_report.risk import RiskContext, SceneEvidence, assess_register

    path = tmp_path / f"register_{i}.yaml"
    path.write_bytes(mutations(text, rng))
    register = load_register(path)
    names = example_scene_names()
    check_register_against(register, names)
    empty = {
        name: SceneEvidence(
            name=name,
            duration_s=1.0,
            observed_s=1.0,
            d_reach_m=1.3,
            within_reach_moving_s=0.0,
            phh_warning=0.5,
        )
        for name in names
    }
    ctx = RiskContext(v_max_mps=1.0, robot_effective_mass_kg=10.0, stopping_time_s=0.45)
    assess_register(register, empty, ctx).to_frame()


@pytest.mark.parametrize(
    ("n_cases", "seed"), [(20, 1), pytest.param(400, 2, marks=pytest.mark.slow)]
)
def test_fuzz_register_raises_only_dra_errors(tmp_path, n_cases, seed):
    text = EXAMPLE_REGISTER.read_text(encoding="utf-8")
    done, findings = run_cases(
        n_cases, seed, lambda rng, i: _fuzz_case(tmp_path, text, rng, i), expected=(DraError,)
    )
    assert done == n_cases
    assert findings == []


def test_repeated_hazards_and_persons_are_refused(write_register):
    def change(d):
        task = d["tasks"][0]
        task["hazards"] = [task["hazards"][0], task["hazards"][0]]
        task["persons"] = ["integrator", "integrator"]

    problems = problems_of(write_register(change))
    assert "hazard ids must not repeat" in problems["tasks[0].hazards"]
    assert "names must not repeat" in problems["tasks[0].persons"]
