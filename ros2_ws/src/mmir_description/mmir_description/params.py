"""Load and validate the robot and surface parameter files of mmir_description.

The YAML files under ``config/`` are the single source of the robot's
numbers (masses, geometry, ratings, sensor poses) and of the friction of each
surface. Everything that needs them (the dynamic model, the URDF, the nodes)
goes through :func:`load_robot` and :func:`load_surface`, which check every
value and name the file and key of anything wrong.

Units are SI and carried in the key names (``mass_kg``, ``crank_radius_m``);
the only exceptions, kept as the paper states them, are angles in degrees and
motor speed in rpm, converted by properties of the returned objects.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

ROBOT_FORMAT = 'mmir-robot-v1'
SURFACES_FORMAT = 'mmir-surfaces-v1'
DIRECTIONS = ('F', 'B', 'T')


class ParameterError(ValueError):
    """A parameter file is missing, malformed, or holds an invalid value."""


def data_dir() -> Path:
    """Return the folder holding ``robots/`` and ``surfaces.yaml``.

    Order: the environment variable ``MMIR_DESCRIPTION_CONFIG``, the installed
    package share (ament index), then the source tree next to this module.
    """
    override = os.environ.get('MMIR_DESCRIPTION_CONFIG')
    if override:
        return Path(override)
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory('mmir_description')) / 'config'
        if share.is_dir():
            return share
    except Exception:  # noqa: BLE001 - ament index absent or package not installed
        pass
    return Path(__file__).resolve().parent.parent / 'config'


# --------------------------------------------------------------------------- records


@dataclass(frozen=True)
class ModuleSpec:
    """One module (rigid body) of the robot."""

    mass_kg: float
    length_m: float
    width_m: float
    height_m: float

    @property
    def yaw_inertia_kg_m2(self) -> float:
        """Moment of inertia about the vertical axis, as a uniform box (kg m^2)."""
        return self.mass_kg * (self.length_m**2 + self.width_m**2) / 12.0


@dataclass(frozen=True)
class SliderCrankSpec:
    """Slider-crank between the modules (Eq. 1 of the paper)."""

    crank_radius_m: float
    coupler_length_m: float
    max_crank_hz: float

    @property
    def stroke_m(self) -> float:
        """Peak-to-peak slider travel (m)."""
        return 2.0 * self.crank_radius_m


@dataclass(frozen=True)
class DcMotorSpec:
    """Brushed DC motor driving the crank."""

    stall_torque_N_m: float
    no_load_speed_rpm: float

    @property
    def no_load_speed_rad_s(self) -> float:
        """No-load speed (rad/s)."""
        return self.no_load_speed_rpm * 2.0 * math.pi / 60.0


@dataclass(frozen=True)
class ServoSpec:
    """Servo setting the relative angle theta between the modules."""

    torque_N_m: float
    max_speed_deg_s: float
    max_angle_deg: float

    @property
    def max_speed_rad_s(self) -> float:
        """Slew-rate limit (rad/s)."""
        return math.radians(self.max_speed_deg_s)

    @property
    def max_angle_rad(self) -> float:
        """Largest |theta| the joint allows (rad)."""
        return math.radians(self.max_angle_deg)


@dataclass(frozen=True)
class SensorMount:
    """Pose of a sensor frame on the electronics module (base_link)."""

    frame_id: str
    xyz_m: tuple[float, float, float]
    rpy_rad: tuple[float, float, float]


@dataclass(frozen=True)
class ImuSpec(SensorMount):
    """The 9-axis IMU."""

    rate_hz: float


@dataclass(frozen=True)
class CameraSpec(SensorMount):
    """The VGA still camera."""

    width_px: int
    height_px: int
    horizontal_fov_deg: float


@dataclass(frozen=True)
class BatterySpec:
    """The battery pack."""

    voltage_V: float
    capacity_mAh: float


@dataclass(frozen=True)
class RobotSpec:
    """Everything the stack knows about one robot, from one validated file."""

    name: str
    description: str
    electronics: ModuleSpec
    motor: ModuleSpec
    slider_crank: SliderCrankSpec
    dc_motor: DcMotorSpec | None
    servo: ServoSpec | None
    imu: ImuSpec
    camera: CameraSpec
    battery: BatterySpec
    source: str

    @property
    def max_theta_rad(self) -> float:
        """Largest commandable |theta| (rad); 0 for a robot without a servo."""
        return self.servo.max_angle_rad if self.servo else 0.0


@dataclass(frozen=True)
class Directional:
    """A friction quantity in the forward, backward and transverse directions."""

    F: float
    B: float
    T: float
    F_std: float
    B_std: float
    T_std: float


@dataclass(frozen=True)
class SurfaceSpec:
    """Friction of the skin on one surface (Table I)."""

    name: str
    description: str
    static: Directional
    intercept: Directional
    slope_N_s_per_m: Directional
    source: str


# --------------------------------------------------------------------------- reading


class _Fields:
    """Typed access to a parsed YAML mapping that names file and key on error."""

    def __init__(self, source: str, data: Any, path: str = ''):
        self.source = source
        self.path = path
        if not isinstance(data, dict):
            self.fail('expected a mapping, got %s' % type(data).__name__)
        self.data = data

    def fail(self, problem: str, key: str | None = None) -> None:
        where = '.'.join(p for p in (self.path, key) if p) or '<top>'
        raise ParameterError(f'{self.source}: {where}: {problem}')

    def raw(self, key: str) -> Any:
        if key not in self.data:
            self.fail('missing key', key)
        return self.data[key]

    def section(self, key: str, optional: bool = False) -> '_Fields | None':
        value = self.raw(key)
        if value is None and optional:
            return None
        return _Fields(self.source, value, '.'.join(p for p in (self.path, key) if p))

    def text(self, key: str) -> str:
        value = self.raw(key)
        if not isinstance(value, str) or not value.strip():
            self.fail('expected a non-empty string', key)
        return value

    def number(
        self, key: str, minimum: float | None = 0.0, strict: bool = False, value: Any = None
    ) -> float:
        value = self.raw(key) if value is None else value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f'expected a number, got {value!r}', key)
        value = float(value)
        if not math.isfinite(value):
            self.fail(f'must be finite, got {value}', key)
        if minimum is not None and (value < minimum or (strict and value == minimum)):
            relation = '>' if strict else '>='
            self.fail(f'must be {relation} {minimum:g}, got {value:g}', key)
        return value

    def positive(self, key: str) -> float:
        return self.number(key, 0.0, strict=True)

    def vector(self, key: str, length: int) -> tuple[float, ...]:
        value = self.raw(key)
        if not isinstance(value, (list, tuple)) or len(value) != length:
            self.fail(f'expected a list of {length} numbers, got {value!r}', key)
        return tuple(self.number(key, None, value=v) for v in value)

    def mean_std(self, key: str) -> tuple[float, float]:
        value = self.raw(key)
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(f'expected [mean, standard deviation], got {value!r}', key)
        return self.number(key, None, value=value[0]), self.number(key, 0.0, value=value[1])


def _read_yaml(path: Path) -> Any:
    try:
        with open(path, encoding='utf-8') as stream:
            return yaml.safe_load(stream)
    except FileNotFoundError:
        raise ParameterError(f'{path}: file not found') from None
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        line = f' at line {mark.line + 1}' if mark else ''
        raise ParameterError(f'{path}: not valid YAML{line}') from None


def _check_format(fields: _Fields, expected: str) -> None:
    found = fields.text('format')
    if found != expected:
        fields.fail(f'expected {expected!r}, got {found!r}', 'format')


def _module(fields: _Fields) -> ModuleSpec:
    return ModuleSpec(
        fields.positive('mass_kg'),
        fields.positive('length_m'),
        fields.positive('width_m'),
        fields.positive('height_m'),
    )


def _mount(fields: _Fields) -> dict:
    return {
        'frame_id': fields.text('frame_id'),
        'xyz_m': fields.vector('xyz_m', 3),
        'rpy_rad': fields.vector('rpy_rad', 3),
    }


def robot_names() -> list[str]:
    """Names of the robots in the data folder."""
    return sorted(p.stem for p in (data_dir() / 'robots').glob('*.yaml'))


def surface_names(path: str | os.PathLike | None = None) -> list[str]:
    """Names of the surfaces in the surfaces file."""
    return sorted(_surfaces_table(path)[1])


def load_robot(name_or_path: str | os.PathLike) -> RobotSpec:
    """Load a robot by name (``mmir_v2``) or from a YAML file path, validated.

    Raises ParameterError naming the file and key for a missing key, a wrong
    type, a NaN, a non-positive mass or length, or an impossible slider-crank.
    """
    candidate = Path(name_or_path)
    if candidate.suffix in ('.yaml', '.yml') or candidate.exists():
        path = candidate
    else:
        path = data_dir() / 'robots' / f'{name_or_path}.yaml'
        if not path.exists():
            known = ', '.join(robot_names()) or 'none'
            raise ParameterError(f"{path}: unknown robot '{name_or_path}' (known: {known})")
    fields = _Fields(str(path), _read_yaml(path))
    _check_format(fields, ROBOT_FORMAT)
    modules = fields.section('modules')
    crank = fields.section('slider_crank')
    slider_crank = SliderCrankSpec(
        crank.positive('crank_radius_m'),
        crank.positive('coupler_length_m'),
        crank.positive('max_crank_hz'),
    )
    if slider_crank.coupler_length_m <= slider_crank.crank_radius_m:
        crank.fail('must be longer than crank_radius_m for the crank to turn', 'coupler_length_m')
    motor = fields.section('dc_motor', optional=True)
    servo = fields.section('servo', optional=True)
    imu = fields.section('imu')
    camera = fields.section('camera')
    battery = fields.section('battery')
    return RobotSpec(
        name=fields.text('name'),
        description=fields.text('description'),
        electronics=_module(modules.section('electronics')),
        motor=_module(modules.section('motor')),
        slider_crank=slider_crank,
        dc_motor=None
        if motor is None
        else DcMotorSpec(motor.positive('stall_torque_N_m'), motor.positive('no_load_speed_rpm')),
        servo=None
        if servo is None
        else ServoSpec(
            servo.positive('torque_N_m'),
            servo.positive('max_speed_deg_s'),
            servo.number('max_angle_deg'),
        ),
        imu=ImuSpec(**_mount(imu), rate_hz=imu.positive('rate_hz')),
        camera=CameraSpec(
            **_mount(camera),
            width_px=int(camera.positive('width_px')),
            height_px=int(camera.positive('height_px')),
            horizontal_fov_deg=camera.positive('horizontal_fov_deg'),
        ),
        battery=BatterySpec(battery.positive('voltage_V'), battery.positive('capacity_mAh')),
        source=str(path),
    )


def _surfaces_table(path: str | os.PathLike | None) -> tuple[Path, dict]:
    file = Path(path) if path else data_dir() / 'surfaces.yaml'
    fields = _Fields(str(file), _read_yaml(file))
    _check_format(fields, SURFACES_FORMAT)
    table = fields.raw('surfaces')
    if not isinstance(table, dict) or not table:
        fields.fail('expected a mapping of surface names', 'surfaces')
    return file, table


def _directional(fields: _Fields, minimum: float | None) -> Directional:
    values = {}
    for direction in DIRECTIONS:
        mean, std = fields.mean_std(direction)
        if minimum is not None and mean < minimum:
            fields.fail(f'mean must be >= {minimum:g}, got {mean:g}', direction)
        values[direction], values[direction + '_std'] = mean, std
    return Directional(**values)


def load_surface(name: str, path: str | os.PathLike | None = None) -> SurfaceSpec:
    """Load one surface's friction parameters by name, validated.

    Raises ParameterError for an unknown surface (listing the known ones), a
    missing key, a NaN, or a negative coefficient.
    """
    file, table = _surfaces_table(path)
    if name not in table:
        raise ParameterError(
            f"{file}: surfaces: unknown surface '{name}' (known: {', '.join(sorted(table))})"
        )
    fields = _Fields(str(file), table[name], f'surfaces.{name}')
    static = _directional(fields.section('static'), 0.0)
    for direction in DIRECTIONS:
        if getattr(static, direction) <= 0.0:
            fields.fail('static coefficients must be > 0', f'static.{direction}')
    return SurfaceSpec(
        name=name,
        description=fields.text('description'),
        static=static,
        intercept=_directional(fields.section('intercept'), 0.0),
        slope_N_s_per_m=_directional(fields.section('slope_N_s_per_m'), 0.0),
        source=str(file),
    )
