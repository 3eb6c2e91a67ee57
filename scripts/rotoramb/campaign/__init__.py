"""Signature campaigns: a spec's operating points x faults x severities as Dask tasks, each fault
case branched from its operating point's saved steady state (fmi2SerializeFMUstate of both FMUs),
resumable, with a progress bar, a Parquet and CSV table and an HTML report.

    from rotoramb.campaign import run_campaign, Options
    outcome = run_campaign("examples/campaigns/test-stand-small.toml", out="out/c", options=Options(workers=2))

`scripts/campaign` is the command line; docs/campaign.md describes the spec and the outputs.
"""

from .runner import Options, Outcome, run_campaign
from .spec import SpecError, expand, load_spec

__all__ = ["Options", "Outcome", "SpecError", "expand", "load_spec", "run_campaign"]
