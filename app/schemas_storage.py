"""The base of every request model, and the storage policy of a request (top-level ``storage``, outside the scenario so that it
does not change the result's hash): its model and its conversion for the services."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


class RequestModel(BaseModel):
    """Unknown fields, NaN/Infinity and JSON types other than the schema's are refused."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class StorageSpec(RequestModel):
    """What a result keeps besides its fingerprint and summary (``services.results``)."""

    policy: Literal["full", "decimated", "fingerprint"] = Field(
        ..., description="'full': every array at the scenario's rate; 'decimated': at `sample_rate`, within "
                         "`window`; 'fingerprint': no arrays (recomputed on demand: POST .../arrays)")
    sample_rate: float | None = Field(None, gt=0, le=1e7, description="decimated: rate kept [Hz], at most the "
                                      "scenario's simulation.sample_rate; the kept rate is that rate divided by "
                                      "the whole number floor(scenario rate / sample_rate)")
    window: list[float] | None = Field(None, min_length=2, max_length=2,
                                       description="decimated: [t_start, t_end] of simulated time kept [s], within "
                                                   "[simulation.discard, simulation.duration]")

    @model_validator(mode="before")
    @classmethod
    def _plain_name(cls, value: Any) -> Any:
        """``"full"`` and ``"fingerprint"`` (no options) may be given as the bare name."""
        if isinstance(value, str):
            if value not in ("full", "fingerprint"):
                raise ValueError(f"{value!r}: must be 'full', 'fingerprint' or an object "
                                 "{\"policy\": \"decimated\", \"sample_rate\": ..., \"window\": [...]}")
            return {"policy": value}
        return value

    @model_validator(mode="after")
    def _options_of_policy(self) -> "StorageSpec":
        if self.policy == "decimated" and self.sample_rate is None:
            raise ValueError("storage 'decimated' needs 'sample_rate' [Hz]")
        if self.policy != "decimated" and (self.sample_rate is not None or self.window is not None):
            raise ValueError(f"storage {self.policy!r} takes no 'sample_rate' or 'window' (only 'decimated' does)")
        if self.window is not None and not self.window[0] < self.window[1]:
            raise ValueError("storage 'window' must be [t_start, t_end] with t_start < t_end")
        return self

    def as_policy(self) -> dict[str, Any]:
        return self.model_dump(mode="json", exclude_none=True)


StorageField = Annotated[StorageSpec, Field(
    description="what the results keep: 'full', 'fingerprint', or {\"policy\": \"decimated\", \"sample_rate\": Hz, "
                "\"window\": [t_start, t_end]}; outside the scenario, so it does not change the result's hash; "
                "an already submitted scenario keeps the storage of its first submission")]


def storage_policy(value: str | StorageSpec) -> dict[str, Any]:
    """The policy as the services take it."""
    return {"policy": value} if isinstance(value, str) else value.as_policy()
