#!/usr/bin/env python3
"""A Python peer of aerotrack's simulator step (`Env::step` in crates/aerotrack-sim).

What one step does here (ideal sensor, teacher probability as the reward's p):

  1. the action (four integers in -2..2: tilt, pan, roll, zoom) moves the gimbal: each
     angle by alpha * a / zoom degrees, the zoom by beta * a, each clamped to its range;
  2. the vehicle, a unicycle at 12 m/s, turns at a rate that follows an Ornstein-Uhlenbeck
     process (one normal draw);
  3. the UAV, at 300 m, flies toward a point at its standoff on a slowly orbiting bearing
     around the vehicle, through a first-order velocity lag, pushed by a gust (two draws);
  4. the camera's axes come from pan, tilt and roll; the eight corners of the vehicle's
     4.5 x 1.8 x 1.5 m box go through the pinhole (f = 25.6 px per unit of zoom, 1024 x 768
     image);
  5. their convex hull (monotone chain) gives the box's full pixel area, the hull clipped
     to the image (Sutherland-Hodgman) the visible area;
  6. Johnson's criterion: N = sqrt(area) / 2 cycles, lowered by atmospheric contrast over
     the range and by turbulence and motion blur, goes through the target transfer
     probability function P = r^E / (1 + r^E), r = N / N50, E = 2.7 + 0.7 r, times the
     visible fraction;
  7. observation (centre offset, zoom fraction, visible area fraction, found flag) and
     reward 0.1 P - 0.1 |centre offset|, or -0.1 when the vehicle is not in the image.

Our step does more (detector with jitter and latency, gimbal vibration, scenarios), so the
comparison flatters the peer. Three ways of writing the same step are timed:

  PurePTZ       plain Python: floats, tuples and the math module
  NumpyPTZ      numpy arrays for the state, the rotation and the corner projection (the
                hull and the clipping run on .tolist(): on numpy scalars they are slower)
  PTZTrackingEnv  either of the two behind the Gymnasium API, called directly and through
                gym.make("AeroTrackPTZ-v0") with its default wrappers

Usage: python3 bench/peer_env.py [--steps 50000] [--json target/perf/env_peer.json]
Prints the median microseconds per step of each variant (bench/timing.py's idle wait and
per-call perf_counter_ns). The timed steps replay the action cycle of our sim bench
(crates/aerotrack-sim/benches/sim.rs); resets happen outside the timed calls.
"""
import argparse
import math
import os
import random
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from timing import (add_wait_option, apply_wait_option, machine_info,  # noqa: E402
                    measure_quietly, summarise, write_results)  # noqa: E402

# ------------------------------------------------------------------ the world's numbers
DT = 0.1
EPISODE_STEPS = 400
WIDTH, HEIGHT = 1024.0, 768.0
HALF_W, HALF_H = WIDTH / 2.0, HEIGHT / 2.0
FOCAL_PER_ZOOM = HALF_W / 20.0
ZOOM_MIN, ZOOM_MAX, ZOOM_START = 1.0, 400.0, 50.0
ALPHA_DEG, BETA = 50.0, 5.0
TILT_RANGE = (-90.0, 0.0)
ROLL_MAX = 30.0
BOX_LENGTH, BOX_WIDTH, BOX_HEIGHT = 4.5, 1.8, 1.5
VEHICLE_SPEED = 12.0
TURN_TAU, TURN_SIGMA, TURN_MAX = 4.0, math.radians(8.0), math.radians(25.0)
ALTITUDE = 300.0
STANDOFF_RANGE = (200.0, 450.0)
ORBIT_RATE_RANGE = (math.radians(0.5), math.radians(2.0))
UAV_TAU, UAV_GAIN, UAV_MAX_SPEED = 2.0, 0.2, 30.0
GUST_SIGMA, GUST_TAU = 1.0, 3.0
N50, E0, E1 = 8.15, 2.7, 0.7
EXTINCTION_PER_M = 3.912 / 23_000.0
TURBULENCE_RAD = 10e-6
EXPOSURE_S = 0.002
REWARD_M, REWARD_N = 0.1, 0.1
MIN_DEPTH = 0.1

# OU noise scales per step
TURN_NOISE = TURN_SIGMA * math.sqrt(2.0 * DT / TURN_TAU)
GUST_NOISE = GUST_SIGMA * math.sqrt(2.0 * DT / GUST_TAU)

# the box's corners in the vehicle's frame (ahead, left, up)
BOX_OFFSETS = tuple((ahead, left, up)
                    for ahead in (BOX_LENGTH / 2, -BOX_LENGTH / 2)
                    for left in (BOX_WIDTH / 2, -BOX_WIDTH / 2)
                    for up in (0.0, BOX_HEIGHT))


def clamp(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


def wrap_deg(a):
    """Angle in degrees into (-180, 180]."""
    a = math.fmod(a + 180.0, 360.0)
    if a <= 0.0:
        a += 360.0
    return a - 180.0


# ------------------------------------------------------------- polygon work (both cores)
def convex_hull(points):
    """Counter-clockwise hull (Andrew's monotone chain) of a list of (x, y) tuples."""
    pts = sorted(points)
    if len(pts) < 3:
        return pts

    def half(seq):
        chain = []
        for px, py in seq:
            while len(chain) >= 2:
                (ox, oy), (ax, ay) = chain[-2], chain[-1]
                if (ax - ox) * (py - oy) - (ay - oy) * (px - ox) > 0.0:
                    break
                chain.pop()
            chain.append((px, py))
        return chain

    lower, upper = half(pts), half(reversed(pts))
    return lower[:-1] + upper[:-1]


def polygon_area(poly):
    """Shoelace area of a simple polygon (absolute value)."""
    n = len(poly)
    if n < 3:
        return 0.0
    twice = 0.0
    x0, y0 = poly[-1]
    for x1, y1 in poly:
        twice += x0 * y1 - x1 * y0
        x0, y0 = x1, y1
    return abs(twice) * 0.5


def _clip_edge(poly, inside, cut):
    out = []
    if not poly:
        return out
    prev = poly[-1]
    prev_in = inside(prev)
    for cur in poly:
        cur_in = inside(cur)
        if cur_in:
            if not prev_in:
                out.append(cut(prev, cur))
            out.append(cur)
        elif prev_in:
            out.append(cut(prev, cur))
        prev, prev_in = cur, cur_in
    return out


def _cut_x(x):
    def cut(p, q):
        t = (x - p[0]) / (q[0] - p[0])
        return (x, p[1] + t * (q[1] - p[1]))
    return cut


def _cut_y(y):
    def cut(p, q):
        t = (y - p[1]) / (q[1] - p[1])
        return (p[0] + t * (q[0] - p[0]), y)
    return cut


_EDGES = (
    (lambda p: p[0] >= 0.0, _cut_x(0.0)),
    (lambda p: p[0] <= WIDTH, _cut_x(WIDTH)),
    (lambda p: p[1] >= 0.0, _cut_y(0.0)),
    (lambda p: p[1] <= HEIGHT, _cut_y(HEIGHT)),
)


def clip_to_image(poly):
    """Sutherland-Hodgman: the convex polygon `poly` cut to the image rectangle (returned
    as it is when it lies inside the image)."""
    xs = [p[0] for p in poly]
    ys = [p[1] for p in poly]
    if min(xs) >= 0.0 and max(xs) <= WIDTH and min(ys) >= 0.0 and max(ys) <= HEIGHT:
        return poly
    for inside, cut in _EDGES:
        poly = _clip_edge(poly, inside, cut)
        if not poly:
            break
    return poly


def ttpf(ratio):
    """Johnson/ACQUIRE transfer probability of the cycle ratio N / N50."""
    if ratio <= 0.0:
        return 0.0
    e = E0 + E1 * ratio
    if ratio >= 1.0:
        return 1.0 / (1.0 + ratio ** -e)
    t = ratio ** e
    return t / (1.0 + t)


def frame_outcome(corners_px, centre_px, full_ok, range_m, focal, slew_rad_s, zoom):
    """From the projected corners and centre: observation tuple, reward and p."""
    if full_ok:
        hull = convex_hull(corners_px)
        full_area = polygon_area(hull)
        visible_area = polygon_area(clip_to_image(hull))
    else:
        full_area = visible_area = 0.0
    p = 0.0
    if full_area > 0.0 and visible_area > 0.0:
        turb = TURBULENCE_RAD * focal
        blur = slew_rad_s * EXPOSURE_S * focal
        cycles = (0.5 * math.sqrt(full_area) * math.exp(-EXTINCTION_PER_M * range_m)
                  / math.sqrt(1.0 + turb * turb + blur * blur))
        p = clamp(ttpf(cycles / N50) * (visible_area / full_area), 0.0, 1.0)
    u, v = centre_px
    zoom_fraction = zoom / ZOOM_MAX
    if full_ok and 0.0 <= u <= WIDTH and 0.0 <= v <= HEIGHT:
        x, y = (u - HALF_W) / WIDTH, (v - HALF_H) / HEIGHT
        obs = (x, y, zoom_fraction, visible_area / (WIDTH * HEIGHT), 1.0)
        reward = REWARD_M * p - REWARD_N * math.sqrt(x * x + y * y)
    else:
        obs = (0.0, 0.0, zoom_fraction, 0.0, 0.0)
        reward = -REWARD_N
    return obs, reward, p


# ---------------------------------------------------------------------- start of episode
def draw_start(rng):
    """Vehicle heading; UAV bearing, standoff and orbit rate: the episode's random start."""
    heading = rng.uniform(-math.pi, math.pi)
    bearing = rng.uniform(-math.pi, math.pi)
    standoff = rng.uniform(*STANDOFF_RANGE)
    rate = rng.uniform(*ORBIT_RATE_RANGE) * (1.0 if rng.random() < 0.5 else -1.0)
    return heading, bearing, standoff, rate


def aim(dx, dy, dz):
    """Pan and tilt in degrees that look along (dx, dy, dz)."""
    return math.degrees(math.atan2(dy, dx)), math.degrees(math.atan2(dz, math.hypot(dx, dy)))


# ----------------------------------------------------------------------- plain Python
class PurePTZ:
    """The step in plain Python."""

    def __init__(self, seed=0):
        self.reset(seed)

    def reset(self, seed=None):
        self.rng = rng = random.Random(seed)
        self.heading, bearing, self.standoff, self.orbit_rate = draw_start(rng)
        self.bearing = bearing
        self.vx = self.vy = 0.0
        self.turn = 0.0
        ux = self.vx + self.standoff * math.cos(bearing)
        uy = self.vy + self.standoff * math.sin(bearing)
        self.ux, self.uy, self.uz = ux, uy, ALTITUDE
        tx, ty = -math.sin(bearing) * self.standoff, math.cos(bearing) * self.standoff
        self.uvx = VEHICLE_SPEED * math.cos(self.heading) + self.orbit_rate * tx
        self.uvy = VEHICLE_SPEED * math.sin(self.heading) + self.orbit_rate * ty
        self.gx = self.gy = 0.0
        self.pan, self.tilt = aim(self.vx - ux, self.vy - uy, BOX_HEIGHT / 2 - ALTITUDE)
        self.roll, self.zoom = 0.0, ZOOM_START
        self.prev_forward = None
        self.t = 0
        obs, _, _ = self._render()
        return obs, {}

    def step(self, action):
        a_tilt, a_pan, a_roll, a_zoom = action
        # 1. gimbal
        k = ALPHA_DEG / self.zoom
        self.tilt = clamp(self.tilt + k * a_tilt, *TILT_RANGE)
        self.pan = wrap_deg(self.pan + k * a_pan)
        self.roll = clamp(self.roll + k * a_roll, -ROLL_MAX, ROLL_MAX)
        self.zoom = clamp(self.zoom + BETA * a_zoom, ZOOM_MIN, ZOOM_MAX)
        # 2. vehicle
        gauss = self.rng.gauss
        self.turn = clamp(self.turn - self.turn * DT / TURN_TAU + TURN_NOISE * gauss(0.0, 1.0),
                          -TURN_MAX, TURN_MAX)
        self.heading += self.turn * DT
        vvx = VEHICLE_SPEED * math.cos(self.heading)
        vvy = VEHICLE_SPEED * math.sin(self.heading)
        self.vx += vvx * DT
        self.vy += vvy * DT
        # 3. UAV: orbiting standoff point, velocity lag, gust
        self.bearing += self.orbit_rate * DT
        cb, sb = math.cos(self.bearing), math.sin(self.bearing)
        s = self.standoff
        cmd_x = vvx - self.orbit_rate * s * sb + UAV_GAIN * (self.vx + s * cb - self.ux)
        cmd_y = vvy + self.orbit_rate * s * cb + UAV_GAIN * (self.vy + s * sb - self.uy)
        speed = math.hypot(cmd_x, cmd_y)
        if speed > UAV_MAX_SPEED:
            cmd_x *= UAV_MAX_SPEED / speed
            cmd_y *= UAV_MAX_SPEED / speed
        self.uvx += (cmd_x - self.uvx) * DT / UAV_TAU
        self.uvy += (cmd_y - self.uvy) * DT / UAV_TAU
        self.gx += -self.gx * DT / GUST_TAU + GUST_NOISE * gauss(0.0, 1.0)
        self.gy += -self.gy * DT / GUST_TAU + GUST_NOISE * gauss(0.0, 1.0)
        self.ux += (self.uvx + self.gx) * DT
        self.uy += (self.uvy + self.gy) * DT
        self.t += 1
        obs, reward, p = self._render()
        return obs, reward, False, self.t >= EPISODE_STEPS, {"p": p}

    def _render(self):
        # 4. camera axes: forward, left and up, rolled about forward
        pan, tilt, roll = math.radians(self.pan), math.radians(self.tilt), math.radians(self.roll)
        cp, sp = math.cos(pan), math.sin(pan)
        ct, st = math.cos(tilt), math.sin(tilt)
        cr, sr = math.cos(roll), math.sin(roll)
        fx, fy, fz = ct * cp, ct * sp, st
        lx, ly, lz = -cr * sp - sr * st * cp, cr * cp - sr * st * sp, sr * ct
        ux_, uy_, uz_ = sr * sp - cr * st * cp, -sr * cp - cr * st * sp, cr * ct
        focal = FOCAL_PER_ZOOM * self.zoom
        prev = self.prev_forward
        slew = 0.0 if prev is None else math.sqrt(
            (fx - prev[0]) ** 2 + (fy - prev[1]) ** 2 + (fz - prev[2]) ** 2) / DT
        self.prev_forward = (fx, fy, fz)
        # corners through the pinhole
        ch, sh = math.cos(self.heading), math.sin(self.heading)
        ox, oy, oz = self.vx - self.ux, self.vy - self.uy, -self.uz
        corners = []
        ok = True
        for ahead, left, up in BOX_OFFSETS:
            dx = ox + ch * ahead - sh * left
            dy = oy + sh * ahead + ch * left
            dz = oz + up
            depth = fx * dx + fy * dy + fz * dz
            if depth < MIN_DEPTH:
                ok = False
                break
            k = focal / depth
            corners.append((HALF_W - k * (lx * dx + ly * dy + lz * dz),
                            HALF_H - k * (ux_ * dx + uy_ * dy + uz_ * dz)))
        dz = oz + BOX_HEIGHT / 2
        depth = fx * ox + fy * oy + fz * dz
        if depth < MIN_DEPTH:
            ok = False
            centre = (-1.0, -1.0)
        else:
            k = focal / depth
            centre = (HALF_W - k * (lx * ox + ly * oy + lz * dz),
                      HALF_H - k * (ux_ * ox + uy_ * oy + uz_ * dz))
        range_m = math.sqrt(ox * ox + oy * oy + dz * dz)
        return frame_outcome(corners, centre, ok, range_m, focal, slew, self.zoom)


# ----------------------------------------------------------------------------- numpy
_BOX_NP = np.array(BOX_OFFSETS)
_CENTRE_NP = np.array([0.0, 0.0, BOX_HEIGHT / 2])
_HALF_NP = np.array([HALF_W, HALF_H])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


class NumpyPTZ:
    """The same step with numpy state vectors and matrix products (same draws, so the
    same rewards as PurePTZ up to rounding)."""

    _lo = np.array([TILT_RANGE[0], -ROLL_MAX, ZOOM_MIN])
    _hi = np.array([TILT_RANGE[1], ROLL_MAX, ZOOM_MAX])

    def __init__(self, seed=0):
        self.reset(seed)

    def reset(self, seed=None):
        self.rng = rng = random.Random(seed)
        heading, self.bearing, self.standoff, self.orbit_rate = draw_start(rng)
        self.heading = heading
        self.turn = 0.0
        self.vehicle = np.zeros(2)
        radial = np.array([math.cos(self.bearing), math.sin(self.bearing)])
        self.uav = np.array([*(self.vehicle + self.standoff * radial), ALTITUDE])
        tangent = np.array([-radial[1], radial[0]]) * self.standoff
        self.uav_vel = VEHICLE_SPEED * np.array([math.cos(heading), math.sin(heading)]) \
            + self.orbit_rate * tangent
        self.gust = np.zeros(2)
        d = np.array([*self.vehicle, BOX_HEIGHT / 2]) - self.uav
        pan, tilt = aim(*d)
        # gimbal: pan, then tilt, roll, zoom (the clamped ones together)
        self.pan = pan
        self.trz = np.array([tilt, 0.0, ZOOM_START])
        self.prev_forward = None
        self.t = 0
        obs, _, _ = self._render()
        return np.asarray(obs), {}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        k = ALPHA_DEG / self.trz[2]
        self.pan = wrap_deg(self.pan + k * a[1])
        self.trz += np.array([k * a[0], k * a[2], BETA * a[3]])
        np.clip(self.trz, self._lo, self._hi, out=self.trz)
        gauss = self.rng.gauss
        self.turn = clamp(self.turn - self.turn * DT / TURN_TAU + TURN_NOISE * gauss(0.0, 1.0),
                          -TURN_MAX, TURN_MAX)
        self.heading += self.turn * DT
        vel = VEHICLE_SPEED * np.array([np.cos(self.heading), np.sin(self.heading)])
        self.vehicle += vel * DT
        self.bearing += self.orbit_rate * DT
        radial = np.array([np.cos(self.bearing), np.sin(self.bearing)])
        tangent = np.array([-radial[1], radial[0]])
        s = self.standoff
        cmd = vel + self.orbit_rate * s * tangent \
            + UAV_GAIN * (self.vehicle + s * radial - self.uav[:2])
        speed = np.linalg.norm(cmd)
        if speed > UAV_MAX_SPEED:
            cmd *= UAV_MAX_SPEED / speed
        self.uav_vel += (cmd - self.uav_vel) * (DT / UAV_TAU)
        noise = np.array([gauss(0.0, 1.0), gauss(0.0, 1.0)])
        self.gust += -self.gust * (DT / GUST_TAU) + GUST_NOISE * noise
        self.uav[:2] += (self.uav_vel + self.gust) * DT
        self.t += 1
        obs, reward, p = self._render()
        return np.asarray(obs), reward, False, self.t >= EPISODE_STEPS, {"p": p}

    def _render(self):
        tilt, roll, zoom = self.trz
        # columns: forward, left, up
        axes = _rz(math.radians(self.pan)) @ _ry(-math.radians(tilt)) @ _rx(math.radians(roll))
        forward = axes[:, 0]
        focal = FOCAL_PER_ZOOM * zoom
        slew = 0.0 if self.prev_forward is None else \
            float(np.linalg.norm(forward - self.prev_forward)) / DT
        self.prev_forward = forward.copy()
        ground = np.array([*self.vehicle, 0.0])
        world = _BOX_NP @ _rz(self.heading).T + ground
        cam = (world - self.uav) @ axes            # (8, 3): depth, left, up
        centre_cam = (ground + _CENTRE_NP - self.uav) @ axes
        ok = bool(cam[:, 0].min() >= MIN_DEPTH and centre_cam[0] >= MIN_DEPTH)
        if ok:
            px = _HALF_NP - focal * cam[:, 1:] / cam[:, :1]
            centre = _HALF_NP - focal * centre_cam[1:] / centre_cam[0]
            corners = [tuple(p) for p in px.tolist()]
            centre = tuple(centre.tolist())
        else:
            corners, centre = [], (-1.0, -1.0)
        range_m = float(np.linalg.norm(ground + _CENTRE_NP - self.uav))
        return frame_outcome(corners, centre, ok, range_m, focal, slew, float(zoom))


# ------------------------------------------------------------------------- Gymnasium
ENV_ID = "AeroTrackPTZ-v0"
CORES = {"pure": PurePTZ, "numpy": NumpyPTZ}

try:
    import gymnasium as gym
    from gymnasium import spaces

    class PTZTrackingEnv(gym.Env):
        """The PTZ step behind the Gymnasium API: actions MultiDiscrete([5, 5, 5, 5])
        (index 2 = hold), observations float32 of shape (5,)."""

        metadata = {"render_modes": []}

        def __init__(self, core="pure"):
            self.core = CORES[core](0)
            self.observation_space = spaces.Box(-np.inf, np.inf, shape=(5,), dtype=np.float32)
            self.action_space = spaces.MultiDiscrete([5, 5, 5, 5])

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            obs, info = self.core.reset(seed)
            return np.asarray(obs, dtype=np.float32), info

        def step(self, action):
            moves = [int(v) - 2 for v in action]
            obs, reward, terminated, truncated, info = self.core.step(moves)
            return np.asarray(obs, dtype=np.float32), float(reward), terminated, truncated, info

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=PTZTrackingEnv, max_episode_steps=EPISODE_STEPS)
except ImportError:  # the plain and numpy variants still run
    gym = None


# --------------------------------------------------------------------------- timing
class NoOp:
    """The timing loop's own cost: a step that does nothing."""

    def reset(self, seed=None):
        return None, {}

    def step(self, action):
        return None, 0.0, False, False, {}


def time_env(env, actions, steps, warmup=2000):
    """Median per-step time of `env` over `steps` timed steps; resets are not timed."""

    def run():
        clock = time.perf_counter_ns
        episode = 0
        env.reset(seed=episode)
        for i in range(warmup):
            if any(env.step(actions[i % len(actions)])[2:4]):
                episode += 1
                env.reset(seed=episode)
        samples = np.empty(steps, dtype=np.int64)
        total = 0.0
        for i in range(steps):
            a = actions[i % len(actions)]
            t0 = clock()
            _, reward, terminated, truncated, _ = env.step(a)
            samples[i] = clock() - t0
            total += reward
            if terminated or truncated:
                episode += 1
                env.reset(seed=episode)
        return dict(summarise(samples), reward_sum=total)

    return measure_quietly(run)


def bench_actions(n=EPISODE_STEPS):
    """The fixed action cycle of crates/aerotrack-sim/benches/sim.rs (tilt sweeps, pan half
    as fast the other way, no roll, zoom out / hold / in for 40 steps each)."""
    out = []
    for i in range(n):
        a = i * 7 % 5 - 2
        out.append((a, -int(a / 2), 0, (i // 40) % 3 - 1))
    return out


def in_view_share(actions, steps=4000):
    env = PurePTZ(0)
    seen = 0
    for i in range(steps):
        obs, _, _, truncated, _ = env.step(actions[i % len(actions)])
        seen += obs[4] > 0.0
        if truncated:
            env.reset(i)
    return seen / steps


def agreement(steps=2000):
    """Largest reward and observation differences between the two cores over one run."""
    rng = random.Random(7)
    pure, vec = PurePTZ(3), NumpyPTZ(3)
    worst_r = worst_o = 0.0
    found = 0
    for i in range(steps):
        a = [rng.randint(-2, 2) for _ in range(4)]
        o1, r1, _, t1, _ = pure.step(a)
        o2, r2, _, _, _ = vec.step(a)
        worst_r = max(worst_r, abs(r1 - r2))
        worst_o = max(worst_o, max(abs(x - y) for x, y in zip(o1, o2.tolist())))
        found += o1[4] > 0.0
        if t1:
            pure.reset(i)
            vec.reset(i)
    return worst_r, worst_o, found / steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=50_000, help="timed steps per variant")
    ap.add_argument("--json", default=None, help="write the results here")
    add_wait_option(ap)
    args = ap.parse_args()
    apply_wait_option(args)

    dr, do, seen = agreement()
    print(f"check: pure vs numpy, max |reward diff| {dr:.2e}, max |obs diff| {do:.2e}; "
          f"vehicle in view in {seen:.0%} of the steps (random actions)")

    moves = bench_actions()
    indices = [np.array([m + 2 for m in a], dtype=np.int64) for a in moves]
    timed_seen = in_view_share(moves)
    print(f"timed steps: the action cycle of the sim bench; vehicle in view in "
          f"{timed_seen:.0%} of them")

    variants = [
        ("timing loop alone (no-op step)", lambda: NoOp(), moves),
        ("plain Python PurePTZ.step", lambda: PurePTZ(), moves),
        ("numpy NumpyPTZ.step", lambda: NumpyPTZ(), moves),
    ]
    if gym is not None:
        variants += [
            ("gymnasium PTZTrackingEnv(pure).step", lambda: PTZTrackingEnv("pure"), indices),
            (f"gymnasium gym.make('{ENV_ID}').step (pure)", lambda: gym.make(ENV_ID), indices),
            (f"gymnasium gym.make('{ENV_ID}', core='numpy').step",
             lambda: gym.make(ENV_ID, core="numpy"), indices),
        ]
    else:
        print("gymnasium is not installed: its variants are skipped")

    results = []
    for name, make, actions in variants:
        env = make()
        r = dict(name=name, steps=args.steps, **time_env(env, actions, args.steps))
        results.append(r)
        print(f"{name:<52s} median {r['median_us']:8.2f} µs  p10 {r['p10_us']:8.2f}  "
              f"p90 {r['p90_us']:8.2f}  reward sum {r['reward_sum']:10.3f}  "
              f"other load {r['other_load']:.2f}", flush=True)

    meta = machine_info()
    meta.update(gymnasium=None if gym is None else gym.__version__, steps=args.steps,
                check=dict(max_reward_diff=dr, max_obs_diff=do, in_view_random=seen,
                           in_view_timed=timed_seen))
    write_results(meta, results, args.json)


if __name__ == "__main__":
    main()
