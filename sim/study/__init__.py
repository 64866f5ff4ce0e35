"""Monte Carlo studies of door episodes (sec. 9.1, 9.3): grids of angles and uncertainties, perturbed models.

:mod:`.design` says which episodes a study has and how each is keyed;
:mod:`.episodes` runs one batch of them (what a worker does); :mod:`.store` keeps
the rows as a Parquet dataset that survives a kill and resumes; :mod:`.cluster`
runs the pending episodes on Dask; :mod:`.summary` turns the rows into rates with
Wilson intervals, Table 7.2's most frequent sequences and Sobol' indices;
:mod:`.plots` draws them; :mod:`.runner` does all of it for a study, start to
summary, resuming what a folder keeps.  Dask, pyarrow, SALib and matplotlib are imported only
by the modules that use them.
"""

from .design import EpisodeSpec, Perturbation, StudyDesign, episode_key

__all__ = ["EpisodeSpec", "Perturbation", "StudyDesign", "episode_key"]
