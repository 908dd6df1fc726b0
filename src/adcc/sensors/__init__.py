"""Sensors the controller may read besides the joint encoders."""

from adcc.sensors.force_sensor import (
    SENSOR_N_PARAMS,
    ForceSensor,
    force_sensor_measure,
    force_sensor_reset,
    force_sensor_state_size,
)

__all__ = [
    "SENSOR_N_PARAMS",
    "ForceSensor",
    "force_sensor_measure",
    "force_sensor_reset",
    "force_sensor_state_size",
]
