"""Trade studies: parameter sweeps and catalog-wide tables on executors.

A :class:`Study` (base case, swept parameters, sampling, figures) is read from
TOML by :func:`load_study`; :func:`run_study` runs its cases on a process pool
(default), in-process (:class:`SerialExecutor`) or on Dask
(:func:`dask_executor`), warm-starting each case from its solved neighbour and
appending one CSV row per case so that an interrupted study resumes.
:func:`transfer_table` computes a catalog's pair costs on the same executors.
"""

from lawden.study.catalog import DriftPairCost, TransferTable, load_transfer_table, transfer_table
from lawden.study.engine import SerialExecutor, StudyResult, dask_executor, run_case, run_study
from lawden.study.results_file import load_results
from lawden.study.runners import CaseRunner, ImpulsiveTransferRunner, UpperStageRunner, runner_for
from lawden.study.sampling import Case, cases
from lawden.study.spec import Parameter, Study, load_study, study_from_table

__all__ = [
    "Study", "Parameter", "load_study", "study_from_table", "Case", "cases",
    "run_study", "run_case", "StudyResult", "SerialExecutor", "dask_executor", "load_results",
    "CaseRunner", "ImpulsiveTransferRunner", "UpperStageRunner", "runner_for",
    "transfer_table", "load_transfer_table", "TransferTable", "DriftPairCost",
]
