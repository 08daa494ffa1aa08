"""Type stubs of the extension module (crates/shoal-py/src/lib.rs); use the
`shoal` package's functions, which wrap these."""

from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class RawScenario:
    @staticmethod
    def load(name: str, overrides: List[str]) -> "RawScenario": ...
    @staticmethod
    def parse(text: str, name: str, overrides: List[str]) -> "RawScenario": ...
    @staticmethod
    def from_json(json: str, name: str, overrides: List[str]) -> "RawScenario": ...
    @property
    def path(self) -> str: ...
    def check(self, pilot: bool) -> Tuple[str, int]: ...
    def check_text(self) -> str: ...
    def run(
        self,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], List[str], str]: ...

def bundled_dir() -> str: ...
def sweep(name: str, out: str, jobs: Optional[int] = None) -> int: ...
def tune(
    name: str,
    out: str,
    objective: str,
    budget: int,
    seeds: int,
    seed: int,
    gains: Optional[List[str]],
    bounds: List[str],
    jobs: Optional[int] = None,
) -> bool: ...
