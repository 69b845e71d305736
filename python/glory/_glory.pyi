# Type stubs of the compiled module glory._glory (python/src/*.rs). The public API is glory's
# (glory/__init__.py); these say what its wrappers call.
import os
from typing import Any, Callable, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ENGINE_VERSION: str
FORMAT_VERSION: str

_Grid = Union[str, Sequence[float]]
_Progress = Optional[Callable[[float], Any]]

class Table:
    """A droplet table: cross-sections per wavelength, P11 and DoLP per wavelength and angle."""

    @property
    def id(self) -> str: ...
    @property
    def key(self) -> dict[str, Any]: ...
    @property
    def origin(self) -> str: ...
    @property
    def wavelengths_nm(self) -> npt.NDArray[np.float64]: ...
    @property
    def angles_deg(self) -> npt.NDArray[np.float64]: ...
    @property
    def cext_um2(self) -> npt.NDArray[np.float64]: ...
    @property
    def csca_um2(self) -> npt.NDArray[np.float64]: ...
    @property
    def cabs_um2(self) -> npt.NDArray[np.float64]: ...
    @property
    def ssa(self) -> npt.NDArray[np.float64]: ...
    @property
    def g(self) -> npt.NDArray[np.float64]: ...
    @property
    def cback_um2_sr(self) -> npt.NDArray[np.float64]: ...
    @property
    def p11(self) -> npt.NDArray[np.float64]: ...
    @property
    def dolp(self) -> npt.NDArray[np.float64]: ...
    @property
    def moments(self) -> dict[str, float]: ...
    @property
    def tolerance(self) -> float: ...
    @property
    def error_estimate(self) -> float: ...
    @property
    def precision(self) -> str: ...
    @property
    def engine_version(self) -> str: ...
    def to_bytes(self) -> bytes: ...
    def save(self, path: Union[str, os.PathLike[str]]) -> None: ...
    def to_xarray(self) -> Any: ...
    def to_netcdf(self, path: Union[str, os.PathLike[str]], *, engine: Optional[str] = None) -> None: ...
    def export(self, to: str, path: Union[str, os.PathLike[str], None] = None, **settings: Any) -> Any: ...
    def __reduce__(self) -> Tuple[Callable[[bytes], "Table"], Tuple[bytes]]: ...

def mie_batch(
    x: npt.NDArray[np.float64], m_re: float, m_im: float, angles_deg: npt.NDArray[np.float64]
) -> Tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.int64],
    npt.NDArray[np.complex128],
    npt.NDArray[np.complex128],
]: ...
def get_table(
    distribution: Union[str, dict[str, Any]],
    wavelengths_nm: _Grid,
    angles_deg: _Grid,
    index: Union[str, dict[str, Any]],
    temperature_c: Optional[float],
    medium_index: Optional[float],
    tolerance: Optional[float],
    precision: Optional[str],
    progress: _Progress,
    server: Optional[str],
    cache: bool,
    cache_dir: Optional[str],
) -> Table: ...
def get_table_by_id(
    id: str, server: str, progress: _Progress, cache: bool, cache_dir: Optional[str]
) -> Table: ...
def get_family(body: str, server: str, progress: _Progress) -> str: ...
def check_server(url: str) -> None: ...
def table_id(
    distribution: Union[str, dict[str, Any]],
    wavelengths_nm: _Grid,
    angles_deg: _Grid,
    index: Union[str, dict[str, Any]],
    temperature_c: Optional[float],
    medium_index: Optional[float],
    tolerance: Optional[float],
    precision: Optional[str],
) -> str: ...
def open_table(path: str) -> Table: ...
def table_from_bytes(data: bytes) -> Table: ...
def render_picture(
    preset: Optional[str],
    sun_elevation_deg: Optional[float],
    sun_azimuth_deg: Optional[float],
    place: Optional[str],
    local_time: Optional[str],
    sun_spectrum: Optional[str],
    distribution: Optional[str],
    second_distribution: Optional[str],
    visibility_m: Optional[float],
    width: Optional[int],
    height: Optional[int],
    fov_deg: Optional[float],
    wavelengths_nm: Optional[str],
    tolerance: Optional[float],
    exposure: Optional[str],
    bits: Optional[int],
    tone: Optional[str],
    white: Optional[str],
    polariser_deg: Optional[str],
    progress: _Progress,
    server: Optional[str],
    cache: bool,
    cache_dir: Optional[str],
) -> Tuple[Any, ...]: ...
def export_tables(
    tables: Sequence[Table],
    to: str,
    path: Optional[str] = None,
    *,
    streams: int = 16,
    moments: Optional[int] = None,
    moment_cutoff: float = 1e-5,
    number_density_cm3: float = 100.0,
    unit_m: float = 1.0,
    phase_tolerance: float = 1e-2,
    sun: str = "etr",
    white: str = "sun",
    angles_deg: Optional[str] = None,
) -> Optional[bytes]: ...
