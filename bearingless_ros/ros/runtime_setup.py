"""The node's ``RotorRuntime`` from its parameters and model file: the
blades it steps, its input limits, the integrator's options and the rotor
inflow's update interval.  No rclpy here."""
from __future__ import annotations

from ..analyses.dynamics import TimeOptions
from ..rotor import RotorRuntime
from ..rotor.arrangement import blade_set
from .parameters import NodeSettings, RotorSpeeds, inflow_interval

__all__ = ["build_runtime"]


def build_runtime(settings: NodeSettings, cfg, speeds: RotorSpeeds, trimmed: bool) -> RotorRuntime:
    """The runtime of ``settings`` (``parameters.read_settings``) on the model
    ``cfg`` (``load_config``) with the speed limits ``speeds``; a trimmed
    start (``trimmed``) begins at the speed command, else at
    ``initial_rotor_speed``.  ``ValueError`` naming ``blades`` if the set is
    not one of the model's rotor."""
    try:
        stepped = blade_set(settings.blades, cfg.n_blades)
    except ValueError as exc:
        raise ValueError(f"parameter blades {list(settings.blades)}: {exc} ({cfg.path} has rotor.blades "
                         f"{cfg.n_blades})") from None
    return RotorRuntime.from_config(
        cfg, settings.time_step, rotor_acceleration=speeds.acceleration, max_rotor_speed=speeds.max_speed,
        max_force=settings.max_load_force, max_moment=settings.max_load_moment,
        initial_speed=speeds.command if trimmed else settings.initial_rotor_speed,
        max_pitch=settings.max_pitch, pitch_rate=settings.pitch_rate,
        max_hub_velocity=settings.max_hub_velocity, max_body_rate=settings.max_body_rate,
        max_hub_acceleration=settings.max_hub_acceleration, max_body_acceleration=settings.max_body_acceleration,
        max_airload_force=settings.max_airload_force, max_airload_moment=settings.max_airload_moment,
        max_airload_points=settings.max_airload_points, max_bulk_loads=settings.max_bulk_loads,
        options=TimeOptions(rho_inf=settings.rho_inf, tolerance=settings.newton_tolerance,
                            convergence=settings.convergence), blades=stepped,
        **inflow_interval(settings, cfg.data.get("aerodynamics")))
