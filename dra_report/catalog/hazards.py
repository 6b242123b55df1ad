"""The human-robot collaboration hazards (``hrc_hazards.yaml``) and when an exceedance applies.

Each hazard lists the indicators and ISO/TS 15066 body regions that point to it
(docs/method.md section 4), its kind of body contact, which decides the severity of its
initial risk (docs/method.md section 8), and the inherently-safe-design options that remove
it when no safety function can reach its PLr.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from dra_report.catalog.common import ANY_REGION, BODY_REGIONS, IndicatorName, Sourced
from dra_report.errors import unknown_name_message


class Hazard(Sourced):
    """An HRC hazard entry (``hrc_hazards.yaml``).

    Attributes:
        id: ``HRC-...`` (``HRC-IMPACT-HEAD``).
        title: one-line title for the report.
        iso12100_group: id of the ISO 12100 Annex B group it belongs to.
        description: the hazardous situation.
        indicators: indicators whose exceedance is evidence of it (may be empty: then no
            exceedance maps to it and the assessor checks it by other means).
        body_regions: ISO/TS 15066 body regions it concerns, or ``("any",)``.
        consequences: possible harm.
        references: ids from ``references.yaml``.
        contact: kind of body contact: ``transient`` (impact), ``quasi_static`` (clamping,
            crushing) or ``none`` (no body contact of its own: separation, inattention, high
            speed, dropped payload, unexpected start).
        severity: ``S1`` or ``S2`` for a hazard of contact ``none``; ``None`` otherwise (the
            severity then follows from the body model and the unrestricted speed).
        severity_source: why that severity (required with ``severity``).
        design_measures: inherently-safe-design options (ISO 12100 6.2) that remove or reduce
            the hazard without a safety function; named when a design change is required.
    """

    id: str = Field(pattern=r"^HRC-[A-Z0-9]+(-[A-Z0-9]+)*$")
    title: str = Field(min_length=1)
    iso12100_group: str = Field(min_length=1)
    description: str = Field(min_length=1)
    indicators: tuple[IndicatorName, ...]
    body_regions: tuple[str, ...] = Field(min_length=1)
    consequences: tuple[str, ...] = Field(min_length=1)
    references: tuple[str, ...] = Field(min_length=1)
    contact: Literal["transient", "quasi_static", "none"]
    severity: Literal["S1", "S2"] | None = None
    severity_source: str = ""
    design_measures: tuple[str, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _severity_with_source(self) -> Hazard:
        if self.contact != "none" and self.severity is not None:
            raise ValueError(
                f"severity is given only for contact 'none' (contact is '{self.contact}': the "
                "severity follows from the body model and the unrestricted speed)"
            )
        if self.severity is not None and not self.severity_source.strip():
            raise ValueError("severity_source is required with severity")
        return self

    @field_validator("indicators")
    @classmethod
    def _unique_indicators(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        if len(set(value)) != len(value):
            raise ValueError(f"indicators must not repeat, got {list(value)}")
        return value

    @field_validator("body_regions")
    @classmethod
    def _known_regions(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        if ANY_REGION in value and len(value) > 1:
            raise ValueError(f"'{ANY_REGION}' must be the only body region, got {list(value)}")
        for name in value:
            if name != ANY_REGION and name not in BODY_REGIONS:
                raise ValueError(
                    unknown_name_message("body region", name, [*BODY_REGIONS, ANY_REGION])
                )
        if len(set(value)) != len(value):
            raise ValueError(f"body regions must not repeat, got {list(value)}")
        return value

    def applies_to(self, indicator: str, body_region: str | None) -> bool:
        """Whether an exceedance of ``indicator`` at ``body_region`` is evidence of this hazard.

        Args:
            indicator: one of :data:`HAZARD_INDICATORS`.
            body_region: region of the closest body part; ``None`` when unknown, which
                rules out no region.
        """
        if indicator not in self.indicators:
            return False
        return (
            body_region is None
            or ANY_REGION in self.body_regions
            or (body_region in self.body_regions)
        )
