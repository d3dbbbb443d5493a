"""The MuJoCo scene, built in code: plate with a chamfered 36 mm hole, bearing, drive, F/T.

Why a ring of convex pieces: MuJoCo collides convex shapes only, so the hole is made of
`segments` convex prisms around the circle. Each prism's inner face is a chord at the
hole radius (the wall), cut at the top by a 45 degree facet (the chamfer); the prism is
convex, so it is one mesh geom whose hull is exact. The plate is a mocap body: each
attempt moves it by the lateral pose noise, i.e. the hole is not where the robot thinks.

Frames: world z up; the origin is the *nominal* hole's floor centre, so a fully seated
bearing has tool z = 0 (the behaviour tree's `hole.z`). The tool centre point (TCP) is
the centre of the bearing's bottom face; the slide joints x, y, z carry it directly, so
joint positions are the TCP position. The F/T site sits `sensor_to_tip` above the TCP on
the gripper body (the child of the wrist), with its z axis pointing down the tool, as a
wrist sensor on a downward-pointing UR tool flange does (see `preempt.sim.sensor`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from preempt.sim.config import SimConfig

__all__ = ["build_model", "ring_segment_vertices", "scene_xml"]

# moving bodies, outermost first; each carries a 1-DOF joint except the gripper
_STAGES = (
    ("carriage_x", "slide", "1 0 0"),
    ("carriage_y", "slide", "0 1 0"),
    ("carriage_z", "slide", "0 0 1"),
    ("wrist", "hinge", "0 0 1"),
)
JOINTS = ("x", "y", "z", "rz")


def ring_segment_vertices(cfg: SimConfig, k: int) -> np.ndarray:
    """Vertices (10, 3) of the k-th convex ring prism: a chamfered chord of the hole.

    Profile (radius, z) of the section: inner wall (r_h, 0) .. (r_h, D - c), chamfer to
    (r_h + c, D), top to (R_o, D), outer wall down to (R_o, 0). Radii are divided by
    cos(pi / N) at the two edge angles, so the inner face's chord touches the circle of
    radius r_h at its middle: the hole's inscribed radius is exactly r_h.
    """
    g = cfg.geometry
    n = g.segments
    half = math.pi / n
    r_h, c, depth, r_o = g.hole_radius, g.chamfer, g.hole_depth, g.ring_outer_radius
    profile = np.array([[r_h, 0.0], [r_h, depth - c], [r_h + c, depth], [r_o, depth], [r_o, 0.0]])
    centre = 2.0 * half * k
    angles = np.array([centre - half, centre + half])
    scale = profile[:, 0] / math.cos(half)
    xs = np.outer(np.cos(angles), scale).ravel()
    ys = np.outer(np.sin(angles), scale).ravel()
    zs = np.tile(profile[:, 1], 2)
    return np.column_stack([xs, ys, zs])


def _fmt(values: np.ndarray | list[float] | tuple[float, ...]) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _plate_xml(cfg: SimConfig) -> tuple[str, str, str]:
    """The plate's ring meshes (assets), their geoms and the visual fill strips around them."""
    g = cfg.geometry
    meshes = "\n".join(
        f'    <mesh name="ring{k}" vertex="{_fmt(ring_segment_vertices(cfg, k))}"/>'
        for k in range(g.segments)
    )
    ring = "\n".join(
        f'      <geom name="ring{k}" type="mesh" mesh="ring{k}" class="plate"/>'
        for k in range(g.segments)
    )
    half = g.plate_size / 2.0
    inner = 0.7 * g.ring_outer_radius  # visual fill strips start inside the ring's hull
    depth = g.hole_depth
    fill = []
    for sx in (-1, 1):
        cx = sx * (inner + half) / 2.0
        fill.append((cx, 0.0, (half - inner) / 2.0, half))
        fill.append((0.0, sx * (inner + half) / 2.0, inner, (half - inner) / 2.0))
    fills = "\n".join(
        f'      <geom type="box" class="visual" rgba="0.55 0.57 0.6 1" material="matte" '
        f'pos="{cx:.6g} {cy:.6g} {depth / 2:.6g}" size="{sx:.6g} {sy:.6g} {depth / 2:.6g}"/>'
        for cx, cy, sx, sy in fill
    )
    return meshes, ring, fills


def _gripper_xml(cfg: SimConfig, pad: str, inertia_rz: float) -> str:
    """The gripper body: F/T site, the bearing (the only colliding geom) and the fingers."""
    g, d = cfg.geometry, cfg.drive
    r_b, h_b = g.bearing_radius, g.bearing_height
    lever = g.sensor_to_tip
    finger_x = r_b + 0.005
    return f"""{pad}<body name="gripper" gravcomp="1">
{pad}  <inertial pos="0 0 {lever / 2:.6g}" mass="{d.carriage_mass}"
{pad}    diaginertia="{inertia_rz:.6g} {inertia_rz:.6g} {inertia_rz:.6g}"/>
{pad}  <site name="ft" pos="0 0 {lever:.6g}" quat="0 1 0 0" size="0.006"/>
{pad}  <site name="tcp" pos="0 0 0" size="0.002" rgba="1 0 0 1"/>
{pad}  <geom name="bearing" type="cylinder" size="{r_b:.6g} {h_b / 2:.6g}"
{pad}    pos="0 0 {h_b / 2:.6g}" contype="1" conaffinity="0" condim="3"
{pad}    friction="{g.friction} 0.005 0.0001" rgba="0.78 0.8 0.85 1" mass="0"/>
{pad}  <geom type="cylinder" class="visual" size="{r_b * 0.45:.6g} {h_b / 2 + 0.0002:.6g}"
{pad}    pos="0 0 {h_b / 2:.6g}" rgba="0.25 0.25 0.28 1"/>
{pad}  <geom type="box" class="visual" size="0.004 0.012 0.02"
{pad}    pos="{finger_x:.6g} 0 {h_b + 0.012:.6g}"/>
{pad}  <geom type="box" class="visual" size="0.004 0.012 0.02"
{pad}    pos="{-finger_x:.6g} 0 {h_b + 0.012:.6g}"/>
{pad}  <geom type="box" class="visual" rgba="0.2 0.22 0.25 1"
{pad}    size="{finger_x + 0.01:.6g} 0.03 {(lever - h_b - 0.032) / 2:.6g}"
{pad}    pos="0 0 {(lever + h_b + 0.032) / 2:.6g}"/>
{pad}</body>"""


def _drive_xml(cfg: SimConfig) -> tuple[str, str]:
    """The nested stage bodies (x, y, z, rz) around the gripper, and their servos."""
    d = cfg.drive
    # moving masses per axis (each stage and the gripper weigh carriage_mass)
    masses = [d.carriage_mass * (len(_STAGES) + 1 - i) for i in range(len(_STAGES))]
    inertia_rz = 0.5 * d.carriage_mass * (cfg.geometry.bearing_radius + 0.01) ** 2 * 2
    kps = (d.kp_xy, d.kp_xy, d.kp_z, d.kp_rz)
    limits = (d.force_xy, d.force_xy, d.force_z, d.torque_rz)
    kvs = [
        2.0 * d.damping_ratio * math.sqrt(kp * (m if i < 3 else inertia_rz))
        for i, (kp, m) in enumerate(zip(kps, masses, strict=True))
    ]
    bodies_open, bodies_close = [], []
    indent = "    "
    for i, (name, kind, axis) in enumerate(_STAGES):
        pad = indent * (i + 2)
        pos = "0 0 0"
        bodies_open.append(
            f'{pad}<body name="{name}" pos="{pos}" gravcomp="1">\n'
            f'{pad}  <inertial pos="0 0 0" mass="{d.carriage_mass}" '
            f'diaginertia="{inertia_rz:.6g} {inertia_rz:.6g} {inertia_rz:.6g}"/>\n'
            f'{pad}  <joint name="{JOINTS[i]}" type="{kind}" axis="{axis}" armature="0.001"/>'
        )
        bodies_close.insert(0, f"{pad}</body>")
    gripper = _gripper_xml(cfg, indent * (len(_STAGES) + 2), inertia_rz)
    actuators = "\n".join(
        f'    <position name="a_{j}" joint="{j}" kp="{kp:.9g}" kv="{kv:.9g}" '
        f'forcelimited="true" forcerange="{-lim:.6g} {lim:.6g}" ctrllimited="false"/>'
        for j, kp, kv, lim in zip(JOINTS, kps, kvs, limits, strict=True)
    )
    return "\n".join([*bodies_open, gripper, *bodies_close]), actuators


def scene_xml(cfg: SimConfig) -> str:
    """The MJCF text of the scene (no file: the model is compiled from this string)."""
    g = cfg.geometry
    half = g.plate_size / 2.0
    meshes, ring, fills = _plate_xml(cfg)
    drive, actuators = _drive_xml(cfg)
    return f"""<mujoco model="bearing_twist_insert">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{cfg.timestep:.9g}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>
  <default>
    <geom solref="0.003 1" solimp="0.95 0.99 0.0005" margin="0" gap="0"/>
    <default class="plate">
      <geom contype="0" conaffinity="1" condim="3" friction="{g.friction} 0.005 0.0001"
        rgba="0.55 0.57 0.6 1" material="matte"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0" rgba="0.3 0.32 0.36 1"/>
    </default>
  </default>
  <asset>
{meshes}
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
      rgb1="0.92 0.92 0.92" rgb2="0.82 0.82 0.84"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="matte" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <worldbody>
    <!-- no shadows: the shadow map stripes the plate's fill meshes ("shadow acne") -->
    <light pos="0.1 -0.2 0.5" dir="-0.2 0.4 -1" diffuse="0.8 0.8 0.8" castshadow="false"/>
    <light pos="-0.2 0.1 0.4" dir="0.4 -0.2 -1" diffuse="0.4 0.4 0.4" castshadow="false"/>
    <geom type="plane" size="0.3 0.3 0.01" pos="0 0 -0.0101" material="floor"
      contype="0" conaffinity="0"/>
    <camera name="side" pos="0.0 -0.17 0.09" xyaxes="1 0 0 0 0.45 0.89" fovy="45"/>
    <camera name="close" pos="0.0 -0.1 0.045" xyaxes="1 0 0 0 0.4 0.917" fovy="40"/>
    <body name="plate" mocap="true" pos="0 0 0">
      <geom name="base" type="box" class="plate" size="{half:.6g} {half:.6g} 0.005"
        pos="0 0 -0.005"/>
{ring}
{fills}
    </body>
{drive}
  </worldbody>
  <actuator>
{actuators}
  </actuator>
  <sensor>
    <force name="ft_force" site="ft"/>
    <torque name="ft_torque" site="ft"/>
  </sensor>
</mujoco>
"""


def build_model(cfg: SimConfig) -> mujoco.MjModel:
    """Compile the scene; a compile error names the offending XML element."""
    try:
        return mujoco.MjModel.from_xml_string(scene_xml(cfg))
    except ValueError as err:
        raise ValueError(f"preempt.sim: the generated scene does not compile: {err}") from err
