"""The planar tail paper's studies, kept at their first address: the scenario lives in
:mod:`reorient.scenarios.studies`."""

from reorient.scenarios.studies import (
    MACHAIRAS_STUDIES,
    StudyOptions,
    StudyResult,
    StudySpec,
    machairas,
    profile_asymmetry,
    run_study,
    save_machairas,
)

__all__ = ["MACHAIRAS_STUDIES", "StudyOptions", "StudyResult", "StudySpec", "machairas",
           "profile_asymmetry", "run_study", "save_machairas"]
