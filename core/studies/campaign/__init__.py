"""Monte Carlo robustness campaigns: a TOML spec expanded into cases (:mod:`.spec`), flown in
batches on Dask (:mod:`.execute`), stored as Parquet part files (:mod:`.store`), summarized
(:mod:`.report`), one case re-flown alone (:mod:`.refly`); and the small in-process seed
campaign of one design, :func:`seed_envelope` (:mod:`.envelope`), for the dashboard."""

from core.studies.campaign.envelope import SeedEnvelope, seed_envelope
from core.studies.campaign.spec import CampaignSpec, Case, Turbulence, load_spec, spec_from_toml

__all__ = ["CampaignSpec", "Case", "Turbulence", "load_spec", "spec_from_toml", "SeedEnvelope", "seed_envelope"]
