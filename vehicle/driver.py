"""Path-following driver and speed controller of the tractor (numba kernels used by the vehicle callback).

Steering: pure pursuit from the drive-tandem centre (the tractor's rear reference point) to the path point a
look-ahead L_p = max(L_min, T_p v) further along the path than the point nearest the front axle:
    delta = atan(2 L_wb sin(alpha) / L_p),
alpha the angle between the tractor heading and the line from the tandem centre to that point, L_wb the steer-to-
tandem-centre wheelbase. The command is rate-limited at the road wheels and the same angle goes to both knuckles
(no Ackermann correction), which a stiff PD torque holds. Pure pursuit from the rear reference leaves a steady
offset of the front axle on curves; an integral term on the front-axle lateral error trims it
(delta -= K_I int e dt). Speed: PI control of the forward speed by equal drive
torque on the drive-axle wheels, limited to a traction fraction of the weight.
Gains (assumed, chosen for a stable closed loop at 10-30 m/s): T_p = 0.9 s, L_min = 8 m, K_I = 0.004 rad/(m s),
steer rate 0.35 rad/s
(20 deg/s at the wheels, about 400 deg/s at the hand wheel through a 20:1 box), knuckle PD 2e5 N m/rad and
5e3 N m s/rad, speed PI 0.5 1/s and 0.05 1/s^2, torque limit 0.3 g x total mass x wheel radius.
"""
import math

import numba as nb

T_PREVIEW = 0.9
L_MIN = 8.0
STEER_RATE = 0.35
STEER_K = 2.0e5
STEER_C = 5.0e3
PATH_KI = 0.004      # rad/(m s)
SPEED_KP = 0.5
SPEED_KI = 0.05
TRACTION = 0.3


@nb.njit(cache=True)
def project(px, py, ppsi, ds, x, y, hint):
    """Nearest path sample to (x, y), searched from index `hint`, and the signed lateral error (m, + = left of
    the path). Returns (index, arc length, lateral error)."""
    n = px.shape[0]
    k = min(max(hint, 0), n - 1)
    d = (px[k] - x) ** 2 + (py[k] - y) ** 2
    while k + 1 < n and (px[k + 1] - x) ** 2 + (py[k + 1] - y) ** 2 < d:
        k += 1
        d = (px[k] - x) ** 2 + (py[k] - y) ** 2
    while k > 0 and (px[k - 1] - x) ** 2 + (py[k - 1] - y) ** 2 < d:
        k -= 1
        d = (px[k] - x) ** 2 + (py[k] - y) ** 2
    c = math.cos(ppsi[k])
    s = math.sin(ppsi[k])
    along = (x - px[k]) * c + (y - py[k]) * s
    lateral = -(x - px[k]) * s + (y - py[k]) * c
    return k, k * ds + along, lateral


@nb.njit(cache=True)
def pure_pursuit(px, py, ppsi, ds, fx, fy, rx, ry, heading, speed, wheelbase, hint):
    """Steering angle (rad) for front-axle point (fx, fy) and tandem-centre point (rx, ry); returns
    (delta, nearest index, lateral error at the front axle)."""
    k, s_front, e = project(px, py, ppsi, ds, fx, fy, hint)
    lp = max(L_MIN, T_PREVIEW * speed)
    j = min(int((s_front + lp) / ds), px.shape[0] - 1)
    dx = px[j] - rx
    dy = py[j] - ry
    alpha = math.atan2(dy, dx) - heading
    alpha = math.atan2(math.sin(alpha), math.cos(alpha))
    dist = math.hypot(dx, dy)
    return math.atan(2.0 * wheelbase * math.sin(alpha) / dist), k, e
