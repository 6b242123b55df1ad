"""Risk evaluation of one hazardous situation (task, hazard): its estimate and its verdict.

:func:`assess_situation` takes S, F and P from the register's hand estimate or the recordings
(:mod:`dra_report.risk.estimation`), PLr from the risk graph, the measures and safety
functions the register lists for the situation, and decides one of :data:`VERDICTS`
(docs/method.md section 8).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from dra_report.catalog import Catalog, Hazard
from dra_report.iso15066 import Analysis
from dra_report.register import (
    MEASURE_KINDS,
    PHASE_TITLES,
    Measure,
    Register,
    ResidualRisk,
    SafetyFunction,
    Task,
)
from dra_report.risk import estimation
from dra_report.risk._text import listed, secs, val
from dra_report.risk.estimation import Parameter, ParameterEstimate
from dra_report.risk.evidence import SceneEvidence

__all__ = [
    "ADEQUATELY_REDUCED",
    "MEASURES_REQUIRED",
    "NOT_ASSESSABLE",
    "VERDICTS",
    "Situation",
    "assess_situation",
]

NOT_ASSESSABLE = "not assessable from recordings"
MEASURES_REQUIRED = "measures required"
ADEQUATELY_REDUCED = "adequately reduced"
#: The three verdicts, worst first.
VERDICTS: tuple[str, ...] = (NOT_ASSESSABLE, MEASURES_REQUIRED, ADEQUATELY_REDUCED)


@dataclass(frozen=True)
class Situation:
    """One hazardous situation (task, hazard), estimated and evaluated.

    Attributes:
        task_id: the task's id.
        task_name: what the person does.
        phase: the task's life-cycle phase (one of the register's ``PHASES``).
        hazard_id: the catalog hazard's id.
        hazard_title: its title.
        regions: the body regions it concerns.
        hazardous_event: what happens (the catalog's description of the hazard).
        scenes: the scenes that record the task.
        severity: S with its source and evidence.
        frequency: F with its source and evidence.
        avoidance: P with its source and evidence.
        plr: required performance level ``a``-``e``, or ``None`` when S, F or P is unknown.
        measures: the measures that apply, in file order.
        safety_functions: the safety functions those measures rely on, in order of mention.
        decides: the analysis whose violations count (``pfl``, ``ssm`` or ``None`` when
            neither does), from the cell's declared collaborative operation
            (:func:`dra_report.iso15066.deciding_analysis`).
        violations: sentences naming each PFL or SSM violation in the hazard's regions; those
            of the other analysis end in ``(informative: ... decides)``.
        verdict: one of :data:`VERDICTS`.
        reason: why.
        residual_risks: the register's residual risks of the situation.
    """

    task_id: str
    task_name: str
    phase: str
    hazard_id: str
    hazard_title: str
    regions: tuple[str, ...]
    hazardous_event: str
    scenes: tuple[str, ...]
    severity: ParameterEstimate
    frequency: ParameterEstimate
    avoidance: ParameterEstimate
    plr: str | None
    measures: tuple[Measure, ...]
    safety_functions: tuple[SafetyFunction, ...]
    decides: Analysis | None
    violations: tuple[str, ...]
    verdict: str
    reason: str
    residual_risks: tuple[ResidualRisk, ...]

    @property
    def label(self) -> str:
        """``task / hazard``, how other lists name the situation."""
        return f"{self.task_id} / {self.hazard_id}"

    @property
    def phase_title(self) -> str:
        """The phase as a report names it."""
        return PHASE_TITLES[self.phase]

    @property
    def estimates(self) -> tuple[ParameterEstimate, ParameterEstimate, ParameterEstimate]:
        """S, F and P."""
        return (self.severity, self.frequency, self.avoidance)

    @property
    def measures_by_kind(self) -> dict[str, tuple[Measure, ...]]:
        """The measures per step of the three-step method, in the method's order."""
        return {k: tuple(m for m in self.measures if m.kind == k) for k in MEASURE_KINDS}


#: The risk-graph parameters in the order of a situation's estimates.
_PARAMETERS: tuple[Parameter, Parameter, Parameter] = ("S", "F", "P")


def _no_evidence(evidence: Sequence[SceneEvidence]) -> str | None:
    """Why the task's recordings give no evidence; None when they do.

    They give none when no scene records the task, or when no person is observed in any
    frame of its scenes: frames without a person show nothing about the person's risk.
    """
    if not evidence:
        return "no scene records this task"
    if not any(s.observed_s > 0 for s in evidence):
        return (
            "no person is observed in any frame of the task's scenes "
            f"({listed(s.name for s in evidence)})"
        )
    return None


def _hand_or(
    parameter: Parameter,
    register: Register,
    task: Task,
    hazard_id: str,
    from_recordings: ParameterEstimate | None,
    no_evidence: str | None,
) -> ParameterEstimate:
    estimate = register.estimate_for(task.id, hazard_id)
    hand = estimate.value_of(parameter) if estimate is not None else None
    if hand is not None:
        return ParameterEstimate(parameter, hand.value, "hand", hand.justification)
    if from_recordings is not None:
        return from_recordings
    return ParameterEstimate(
        parameter, None, "none", f"{no_evidence} and no estimate in the register"
    )


def _informative(decides: Analysis | None) -> str:
    """The note on a violation of an analysis that does not decide."""
    if decides is None:
        return " (informative: neither analysis decides)"
    return f" (informative: {decides.upper()} decides)"


def _violations(
    regions: Sequence[str], evidence: Sequence[SceneEvidence], decides: Analysis | None
) -> tuple[list[str], list[str]]:
    """The PFL and SSM violations in the hazard's regions: (deciding, informative) sentences.

    Only the violations of the analysis the declared collaborative operation makes decisive
    (docs/method.md sections 7 and 8) make the verdict "measures required"; the others are
    named as informative.
    """
    deciding: list[str] = []
    informative: list[str] = []
    for scene in evidence:
        for r in regions:
            ev = scene.region(r)
            if ev.pfl_violation_frames:
                text = (
                    f"PFL violation on {r} in {scene.name} ({secs(ev.pfl_violation_s)}, rho up to "
                    f"{val(ev.pfl_ratio_max)})"
                )
                if decides == "pfl":
                    deciding.append(text)
                else:
                    informative.append(text + _informative(decides))
            if ev.ssm_violation_frames:
                margin = (
                    f", margin down to {ev.ssm_margin_min_m:.2f} m"
                    if ev.ssm_margin_min_m is not None
                    else ""
                )
                text = f"SSM violation on {r} in {scene.name} ({secs(ev.ssm_violation_s)}{margin})"
                if decides == "ssm":
                    deciding.append(text)
                else:
                    informative.append(text + _informative(decides))
    return deciding, informative


def _verdict(
    *,
    no_evidence: str | None,
    estimates: Sequence[ParameterEstimate],
    plr: str | None,
    measures: Sequence[Measure],
    functions: Sequence[SafetyFunction],
    violations: Sequence[str],
    informative: Sequence[str] = (),
    decides: Analysis | None = "pfl",
) -> tuple[str, str]:
    """The verdict and its reason (docs/method.md section 8).

    ``no_evidence`` says why the task's recordings give no evidence (:func:`_no_evidence`),
    ``None`` when they do. ``violations`` are those of the deciding analysis ``decides``;
    ``informative`` those of the other one, named in the reason without changing the verdict.
    """
    has_scenes = no_evidence is None
    if not has_scenes and not all(e.source == "hand" for e in estimates):
        missing = [e.parameter for e in estimates if e.source != "hand"]
        return NOT_ASSESSABLE, (
            f"{no_evidence} and {', '.join(missing)} "
            f"{'is' if len(missing) == 1 else 'are'} not estimated by hand in the register"
        )
    assert plr is not None  # every estimate has a value here
    reasons = []
    if not functions:
        reasons.append(f"no safety function is listed for this situation (PLr {plr})")
    elif not any(estimation.pl_at_least(f.pl_achieved, plr) for f in functions):
        achieved = listed(f"{f.id} PL {f.pl_achieved}" for f in functions)
        reasons.append(f"no listed safety function achieves PLr {plr} ({achieved})")
    open_measures = [m.id for m in measures if not m.verified]
    if open_measures:
        reasons.append(f"measure(s) not verified: {listed(open_measures)}")
    open_functions = [f.id for f in functions if not f.verified]
    if open_functions:
        reasons.append(f"safety function(s) not verified: {listed(open_functions)}")
    reasons += violations
    if reasons:
        return MEASURES_REQUIRED, "; ".join([*reasons, *informative])
    meeting = listed(
        f"{f.id} PL {f.pl_achieved}"
        for f in functions
        if estimation.pl_at_least(f.pl_achieved, plr)
    )
    text = (
        f"PLr {plr} met by {meeting}; {len(measures)} measure(s) and {len(functions)} safety "
        "function(s), all verified"
    )
    if has_scenes and decides is not None:
        text += (
            f"; no {decides.upper()} violation (the deciding analysis) in the hazard's regions "
            "in the task's scenes"
        )
    elif has_scenes:
        text += "; neither PFL nor SSM decides under the declared collaborative operation"
    return ADEQUATELY_REDUCED, "; ".join([text, *informative])


def assess_situation(
    register: Register,
    task: Task,
    hazard: Hazard,
    evidence: Sequence[SceneEvidence],
    catalog: Catalog,
    *,
    decides: Analysis | None = "pfl",
) -> Situation:
    """Estimate and evaluate one situation.

    Args:
        register: the register.
        task: the task.
        hazard: one of the task's hazards.
        evidence: the evidence of the task's scenes, in the task's order (empty when the task
            has no scene).
        catalog: the catalog (body regions and the risk graph).
        decides: the analysis whose violations make the verdict "measures required"
            (:func:`dra_report.iso15066.deciding_analysis` of the cell's declared
            collaborative operation; ``pfl`` for the default, PFL and SSM both declared).
    """
    regions = estimation.hazard_regions(hazard)
    no_evidence = _no_evidence(evidence)
    recorded = (
        (
            estimation.severity_from_recordings(regions, evidence, catalog),
            estimation.frequency_from_recordings(task.frequency_per_hour, evidence),
            estimation.avoidance_from_recordings(evidence),
        )
        if no_evidence is None
        else (None, None, None)
    )
    estimates = tuple(
        _hand_or(parameter, register, task, hazard.id, from_recordings, no_evidence)
        for parameter, from_recordings in zip(_PARAMETERS, recorded, strict=True)
    )
    severity, frequency, avoidance = estimates
    plr = None
    if all(e.value is not None for e in estimates):
        plr = estimation.required_pl(
            str(severity.value), str(frequency.value), str(avoidance.value), catalog
        )
    measures = register.measures_for(task.id, hazard.id)
    function_ids = dict.fromkeys(m.safety_function for m in measures if m.safety_function)
    functions = tuple(register.safety_function(f) for f in function_ids if f is not None)
    violations, informative = _violations(regions, evidence, decides)
    verdict, reason = _verdict(
        no_evidence=no_evidence,
        estimates=estimates,
        plr=plr,
        measures=measures,
        functions=functions,
        violations=violations,
        informative=informative,
        decides=decides,
    )
    return Situation(
        task_id=task.id,
        task_name=task.name,
        phase=task.phase,
        hazard_id=hazard.id,
        hazard_title=hazard.title,
        regions=regions,
        hazardous_event=hazard.description,
        scenes=tuple(task.scenes),
        severity=severity,
        frequency=frequency,
        avoidance=avoidance,
        plr=plr,
        measures=measures,
        safety_functions=functions,
        decides=decides,
        violations=(*violations, *informative),
        verdict=verdict,
        reason=reason,
        residual_risks=register.residual_risks_for(task.id, hazard.id),
    )
