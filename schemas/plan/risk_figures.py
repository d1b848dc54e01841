"""The Monte Carlo figures of a plan (docs/risk.md says how to read them)."""

from pydantic import Field

from schemas.core.base import Output, Vec3
from schemas.core.enums import ReleaseTrigger
from schemas.request.risk_settings import TruthModel, Uncertainty


class MeanStd(Output):
    mean: float = Field(description="m")
    std: float = Field(description="Sample standard deviation (ddof = 1), m")


class ClearanceQuantiles(Output):
    """Quantiles over the samples of each flight's least clearance above the terrain (eq. 18)."""

    p01: float = Field(description="m")
    p05: float = Field(description="m")
    p50: float = Field(description="m")


class ClearanceBand(Output):
    """The clearance above the terrain (eq. 18) along the flight, over the samples: at each
    of the plan's node times, the 5 % and 50 % quantiles of the flights' clearance there."""

    time_s: list[float] = Field(description="The plan's node times, s from its start")
    p05_m: list[float] = Field(description="5 % of the flights are lower than this there, m")
    p50_m: list[float] = Field(description="The median flight's clearance there, m")


class Probability(Output):
    """A share of the samples, with its Wilson score 95 % interval."""

    estimate: float = Field(description="The share of the samples, 0-1")
    ci95: list[float] = Field(min_length=2, max_length=2, description="[low, high]")


class LandingFigures(Output):
    """Where the payload lands, from the target along the heading and across it (left)."""

    landing_along_m: MeanStd = Field(
        description="Landing from the target along the heading, m (mean and std)"
    )
    landing_cross_m: MeanStd = Field(
        description="Landing from the target across the heading, positive to the left, m"
    )
    cep50_m: float = Field(description="Median radial miss about the target (m)")
    cep90_m: float = Field(description="90 % quantile of the radial miss (m)")


class LoopFigures(LandingFigures):
    """The figures of one loop (open, closed) with one release trigger."""

    release_trigger: ReleaseTrigger = Field(
        description="What fires the release: the clock or the predicted impact"
    )
    min_clearance_m: ClearanceQuantiles = Field(
        description="Quantiles of the flights' least clearance above the terrain, m"
    )
    ground_contact_probability: Probability = Field(
        description="Least clearance below 0: to the terrain, and to any obstacle"
    )
    below_min_clearance_probability: Probability = Field(
        description="Least clearance more than 1 mm below constraints.min_clearance_m"
    )
    stuck_payload_crash_probability: Probability = Field(
        description="The same flight with the payload stuck hits the terrain"
    )
    clearance_band: ClearanceBand | None = Field(
        None, description="The clearance along the flight over the samples (per time, p05/p50)"
    )
    centroid: LandingFigures | None = Field(
        None, description="The mass-weighted centroid's landing (gradual release only)"
    )


class SampledFlight(Output):
    """One sampled closed-loop flight (predicted-impact trigger), ENU about the target."""

    path_m: list[Vec3] = Field(description="The vehicle's positions, a few per second")
    release_m: Vec3 = Field(description="Where the payload left")
    landing_m: Vec3 = Field(description="Where the aimed parcel landed, on the terrain")
    min_clearance_m: float = Field(description="Least height above the terrain of this flight, m")


class ReplanningFigures(Output):
    """The closed loop that re-plans (``risk.replan_hz``): the same samples re-planning and
    flown by the tracker alone."""

    replan_hz: float = Field(description="Re-plans per second during the approach")
    samples: int = Field(description="Samples flown (the first draws of the same seed)")
    replans: int = Field(description="Re-plans that gave a new plan, over all samples")
    failed_replans: int = Field(
        description="Re-plans that gave none (the plan flown was kept): not optimal, or the "
        "estimate already past the release point"
    )
    wall_ms: float = Field(description="Time this took")
    predicted_impact: LoopFigures = Field(description="Re-planning, predicted-impact release")
    time_trigger: LoopFigures = Field(description="Re-planning, released on the clock")
    tracker_only: LoopFigures = Field(
        description="The same samples by the tracker alone, predicted-impact release"
    )


class ModelFormFlight(Output):
    """The plan's nominal controls flown without uncertainty in the truth model."""

    release_trigger: ReleaseTrigger = Field(
        description="What fired the release: the clock (open loop) or the predicted impact"
    )
    miss_m: float = Field(
        description="The aimed parcel's landing from the target along the heading, m "
        "(positive: long)"
    )
    min_clearance_m: float = Field(
        description="Least height above the terrain over the flight and its pull-out, m"
    )


class ModelFormGap(Output):
    """How far the planning model is from the truth model for this plan: its nominal
    controls flown in the truth model, open loop and with the tracker (docs/risk.md)."""

    truth_model: TruthModel = Field(description="The truth model flown, every setting")
    open_loop: ModelFormFlight = Field(description="The planned controls, on the clock")
    closed_loop: ModelFormFlight = Field(
        description="The tracker flying the plan, predicted-impact release"
    )


class Risk(Output):
    """The plan's Monte Carlo under ``uncertainty``: open loop, closed loop, both triggers."""

    samples: int = Field(description="Monte Carlo samples flown")
    seed: int = Field(description="Seed of the draws: the same seed gives the same figures")
    uncertainty: Uncertainty = Field(description="The model used, every field")
    open_loop: LoopFigures = Field(description="The planned controls, released on the clock")
    closed_loop: LoopFigures = Field(
        description="A TV-LQR tracker from the noisy estimate, predicted-impact release"
    )
    closed_loop_time_trigger: LoopFigures = Field(
        description="The same tracker, released on the clock (the paper's system)"
    )
    closed_loop_replanning: ReplanningFigures | None = Field(
        None, description="With risk.replan_hz > 0 in the request"
    )
    sample_flights: list[SampledFlight] | None = Field(
        None, description="With risk.sample_flights > 0 in the request"
    )
    wall_ms: float | None = Field(None, description="Time the assessment took")
    model_form: ModelFormGap | None = Field(
        None, description="The plan flown in the truth model without uncertainty: the gap"
    )
