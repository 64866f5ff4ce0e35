"""Monte Carlo studies of door episodes (sec. 9.1, 9.3): grids of angles and uncertainties, perturbed models.

:mod:`.design` says which episodes a study has and how each is keyed;
:mod:`.episodes` runs one batch of them (what a worker does); :mod:`.store` keeps
the rows as a Parquet dataset that survives a kill and resumes; :mod:`.cluster`
runs the pending episodes on Dask; :mod:`.summary` turns the rows into rates with
Wilson intervals, Table 7.2's most frequent sequences and Sobol' indices;
:mod:`.plots` draws them; :mod:`.runner` does all of it for a study, start to
summary, resuming what a folder keeps; :mod:`.deadlines` bounds every wait for
the cluster, and :mod:`.scheduler` checks an existing scheduler before Dask
trusts it.  Dask, pyarrow, SALib and matplotlib are imported only by the
modules that use them, and nothing is imported with the package itself (the
command line reads the deadlines' defaults at start-up).
"""

from typing import TYPE_CHECKING

from sensorplan.influence.lazy_names import resolver

_WHERE = {"EpisodeSpec": "design", "Perturbation": "design", "StudyDesign": "design", "episode_key": "design",
          "Deadlines": "deadlines"}

__all__ = sorted(_WHERE, key=str)

__getattr__, __dir__ = resolver(__name__, _WHERE)

if TYPE_CHECKING:
    from .deadlines import Deadlines
    from .design import EpisodeSpec, Perturbation, StudyDesign, episode_key
