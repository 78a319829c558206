"""Synthetic images for the camera stub: a checkered floor seen from the camera's pose.

The robot's camera looks forward from the electronics module, a few millimetres
above the floor. The stub renders what an ideal pinhole camera there sees of an
infinite floor tiled with squares fixed in the odom frame (and a plain sky above
the horizon), so images change as the robot moves and turns. Plain numpy.
"""

from __future__ import annotations

import math

import numpy as np

from mmir_robot.geometry import rotation_from_rpy

FLOOR_COLOURS = np.array([[200, 190, 170], [90, 80, 70]], dtype=np.uint8)
SKY_COLOUR = np.array([150, 180, 220], dtype=np.uint8)


class FloorCamera:
    """Renders (height, width, 3) uint8 RGB frames of a checkered floor.

    mount_xyz_m / mount_rpy_rad: camera pose on base_link (base_link on the floor
    plane); horizontal_fov_rad; tile_m: edge of a floor tile (m). Rays are cast for
    blocks of block_px x block_px pixels (the block's centre), so a VGA frame costs a
    few milliseconds and does not stall the node's 200 Hz loop.
    """

    def __init__(
        self,
        width_px: int,
        height_px: int,
        horizontal_fov_rad: float,
        mount_xyz_m=(0.0, 0.0, 0.01),
        mount_rpy_rad=(0.0, 0.0, 0.0),
        tile_m: float = 0.05,
        block_px: int = 4,
    ):
        self.width_px, self.height_px = int(width_px), int(height_px)
        self.tile_m = tile_m
        self.block_px = int(block_px)
        self.mount_xyz = np.asarray(mount_xyz_m, dtype=float)
        focal = 0.5 * width_px / math.tan(0.5 * horizontal_fov_rad)
        centre = 0.5 * (self.block_px - 1)
        u = np.arange(0, self.width_px, self.block_px) + centre - 0.5 * (self.width_px - 1)
        v = np.arange(0, self.height_px, self.block_px) + centre - 0.5 * (self.height_px - 1)
        uu, vv = np.meshgrid(u, v)
        # Rays in the camera's body axes (x forward, y left, z up), then in base_link.
        rays = np.stack([np.full_like(uu, focal), -uu, -vv], axis=-1)
        self._rays_base = rays @ rotation_from_rpy(*mount_rpy_rad).T

    def render(self, x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
        """The frame seen with base_link at (x_m, y_m, yaw_rad) in odom."""
        world = rotation_from_rpy(0.0, 0.0, yaw_rad)
        origin = world @ self.mount_xyz + np.array([x_m, y_m, 0.0])
        rays = self._rays_base @ world.T
        down = rays[..., 2] < -1e-9
        with np.errstate(divide='ignore', invalid='ignore'):
            reach = np.where(down, -origin[2] / rays[..., 2], 0.0)
        fx = origin[0] + reach * rays[..., 0]
        fy = origin[1] + reach * rays[..., 1]
        parity = (np.floor(fx / self.tile_m) + np.floor(fy / self.tile_m)).astype(np.int64) & 1
        blocks = FLOOR_COLOURS[parity]
        blocks[~down] = SKY_COLOUR
        image = np.repeat(np.repeat(blocks, self.block_px, axis=0), self.block_px, axis=1)
        return np.ascontiguousarray(image[: self.height_px, : self.width_px])
