"""Rasterisation primitives shared by the scenes: pure functions on float images.

Images are ``float32`` arrays ``(H, W)`` of radiance in grey levels (0–255 before the sensor
model); pixel ``(u, v)`` has its centre at integer coordinates (OpenCV convention).
"""

from __future__ import annotations

import math

import cv2
import numpy as np


def draw_disc(image: np.ndarray, center_px: tuple[float, float], radius_px: float, value: float) -> None:
    """Blend an anti-aliased disc of grey ``value`` into ``image`` in place.

    Pixel coverage is approximated by ``clip(radius + 0.5 - distance, 0, 1)`` from the pixel
    centre to the disc centre: symmetric about the centre, so the disc's intensity centroid is
    its true sub-pixel centre (what a centroid detector should recover), and exact to within a
    few percent of a pixel's area on the rim. Parts outside the image are clipped.
    """
    h, w = image.shape
    cu, cv = center_px
    reach = radius_px + 1.0
    u0, u1 = int(np.floor(cu - reach)), int(np.ceil(cu + reach)) + 1
    v0, v1 = int(np.floor(cv - reach)), int(np.ceil(cv + reach)) + 1
    u0, v0 = max(u0, 0), max(v0, 0)
    u1, v1 = min(u1, w), min(v1, h)
    if u0 >= u1 or v0 >= v1:
        return
    us = np.arange(u0, u1, dtype=np.float32) - np.float32(cu)
    vs = np.arange(v0, v1, dtype=np.float32) - np.float32(cv)
    dist = np.sqrt(vs[:, None] ** 2 + us[None, :] ** 2)
    cover = np.clip(np.float32(radius_px + 0.5) - dist, 0.0, 1.0)
    patch = image[v0:v1, u0:u1]
    patch += cover * (np.float32(value) - patch)


# --------------------------------------------------------------------------- projection


def pixel_rays(camera) -> np.ndarray:
    """The ray ``(x, y, 1)`` through each pixel centre, camera frame: float64 (H, W, 3).

    A point on the ray at ``s · (x, y, 1)`` is at depth ``s`` (mm along the optical axis).
    """
    v, u = np.mgrid[0 : camera.height_px, 0 : camera.width_px].astype(np.float64)
    return np.stack([(u - camera.cx_px) / camera.fx_px, (v - camera.cy_px) / camera.fy_px, np.ones_like(u)], axis=-1)


def plane_depth_mm(camera, camera_pose, plane_z_mm: float, rays: np.ndarray | None = None) -> np.ndarray:
    """Depth (mm along the optical axis, float64 (H, W)) where each pixel's ray meets the
    reference-frame plane ``z = plane_z_mm``; ``inf`` where it runs parallel or away from it."""
    rays = pixel_rays(camera) if rays is None else rays
    toward = rays @ camera_pose.rotation_matrix[2]  # z component of each ray in the reference frame
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = (plane_z_mm - camera_pose.translation_mm[2]) / toward
    depth[~(depth > 0)] = np.inf
    return depth


def halfspaces_in_camera(equations: np.ndarray, camera_pose) -> np.ndarray:
    """Half-spaces ``n·p + b ≤ 0`` (F, 4) of the reference frame, in the camera frame of ``camera_pose``."""
    r, t = camera_pose.rotation_matrix, camera_pose.translation_mm
    out = np.empty_like(equations)
    out[:, :3] = equations[:, :3] @ r  # (Rᵀ n)ᵀ
    out[:, 3] = equations[:, 3] + equations[:, :3] @ t
    return out


def convex_entry_depth_mm(equations_cam: np.ndarray, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where rays ``s · (x, y, 1)`` (P, 3) from the camera enter a convex solid ``n·p + b ≤ 0`` (F, 4).

    Returns the entry depth ``s`` (P,) (``inf`` for a ray that misses) and the index (P,) of the
    face it enters through (-1 for a miss). The camera is outside the solid. Hand-written
    ray–polytope clipping (Cyrus–Beck): scipy and OpenCV have no batched ray/half-space test.
    """
    n, b = equations_cam[:, :3], equations_cam[:, 3]
    along = rays @ n.T  # (P, F): n·d
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = -b / along  # the depth at which the ray crosses each face's plane
    entering, leaving = along < 0, along > 0
    s_in = np.where(entering, bound, -np.inf)
    face = s_in.argmax(axis=1)
    s_enter = s_in[np.arange(len(rays)), face]
    s_exit = np.where(leaving, bound, np.inf).min(axis=1)
    outside = ((~entering & ~leaving) & (b > 0)).any(axis=1)  # parallel to a face, on its outer side
    hit = (s_enter <= s_exit) & (s_exit > 0) & ~outside & (s_enter > 0)
    return np.where(hit, s_enter, np.inf), np.where(hit, face, -1)


def projection_matrix(camera, camera_pose) -> np.ndarray:
    """The 3 × 4 matrix ``K · [R | t]`` mapping reference-frame points to homogeneous pixels."""
    rt = camera_pose.rotation_matrix.T.copy()  # the inverse pose [Rᵀ | -Rᵀ·t], as Pose.inverse has it
    rt_t = np.empty((3, 4))
    rt_t[:, :3] = rt
    rt_t[:, 3] = -(rt @ camera_pose.translation_mm)
    return camera.intrinsic_matrix() @ rt_t


def project(camera, camera_pose, points_mm: np.ndarray, P: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Pixel positions (N, 2) and depths (N,) (mm) of reference-frame points (N, 3).

    One matrix product for all points: scenes project everything they draw at once. ``P``
    is :func:`projection_matrix` of the same camera and pose, if already at hand.
    """
    P = projection_matrix(camera, camera_pose) if P is None else P
    uvw = np.asarray(points_mm, dtype=np.float64) @ P[:, :3].T
    uvw += P[:, 3]
    z = uvw[:, 2]
    if z.min() > 0:  # every point in front (the common case): no division by zero to silence
        return uvw[:, :2] / z[:, None], z
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = uvw[:, :2] / z[:, None]
    uv[z <= 0] = np.nan
    return uv, z


def plane_homography(
    camera, camera_pose, origin_mm, u_axis, v_axis, mm_per_px: float, P: np.ndarray | None = None
) -> np.ndarray:
    """Homography (3, 3) from texture pixels ``(s, t)`` of a plane to image pixels.

    The plane's texel ``(s, t)`` sits at ``origin_mm + mm_per_px · (s · u_axis + t · v_axis)``
    in the reference frame (``u_axis``, ``v_axis``: orthonormal, in-plane), so with
    ``P = K · [R | t]`` (:func:`projection_matrix`), ``H = [P₃·u·mm, P₃·v·mm, P₃·origin + p₄]``.
    """
    P = projection_matrix(camera, camera_pose) if P is None else P
    basis = np.empty((3, 3))  # columns u·mm, v·mm, origin
    basis[:, 0] = u_axis
    basis[:, 1] = v_axis
    basis[:, :2] *= mm_per_px
    basis[:, 2] = origin_mm
    H = P[:, :3] @ basis
    H[:, 2] += P[:, 3]
    return H


def warp_plane(texture: np.ndarray, homography: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Texture (h, w) float32 seen through ``homography`` in an image of ``shape``; 0 outside it.

    Bilinear sampling: textures are stored at about the image's sampling rate, and pre-blurred,
    so minification does not alias.
    """
    return cv2.warpPerspective(
        texture, homography, (shape[1], shape[0]), None, cv2.INTER_LINEAR, cv2.BORDER_CONSTANT, 0.0
    )


def shifted_homographies(columns: np.ndarray, u0: list[int], v0: list[int]) -> np.ndarray:
    """The homographies (P, 3, 3) of P planes with common in-plane axes, each shifted to draw from
    the corner ``(u0[i], v0[i])`` of its box: ``shift · H`` with ``shift = [[1, 0, -u0], [0, 1, -v0], [0, 0, 1]]``.

    ``columns`` (3, 2 + P): the planes' common first two columns (:func:`plane_homography`), then
    each plane's third.
    """
    H = np.empty((columns.shape[1] - 2, 3, 3))
    H[:, :, :2] = columns[:, :2]
    H[:, :, 2] = columns[:, 2:].T
    H[:, :2] -= np.array((u0, v0), dtype=np.float64).T[:, :, None] * H[:, 2:]  # rows u, v minus u0, v0 × row w
    return H


def composite_plane(
    image: np.ndarray,
    premultiplied: np.ndarray,
    alpha: np.ndarray,
    homography: np.ndarray,
    box: tuple[int, int, int, int],
) -> None:
    """Draw a textured plane with transparency over ``image`` in place (painter's algorithm).

    ``premultiplied`` is value × alpha and ``alpha`` the coverage (0–1), both float32 textures
    of the same size. Only ``box = (u0, v0, u1, v1)`` (within the image), where the plane can
    show, is drawn; ``homography`` maps texels to the box's pixels (:func:`shifted_homographies`).
    """
    u0, v0, u1, v1 = box
    size = (u1 - u0, v1 - v0)  # as warp_plane has it
    a = cv2.warpPerspective(alpha, homography, size, None, cv2.INTER_LINEAR, cv2.BORDER_CONSTANT, 0.0)
    v = cv2.warpPerspective(premultiplied, homography, size, None, cv2.INTER_LINEAR, cv2.BORDER_CONSTANT, 0.0)
    roi = image[v0:v1, u0:u1]
    np.subtract(1.0, a, out=a)
    roi *= a
    roi += v


def bounding_box(points_px: np.ndarray, margin: int = 2) -> tuple[int, int, int, int]:
    """Integer box ``(u0, v0, u1, v1)`` around points (N, 2), widened by ``margin`` px."""
    u, v = points_px[:, 0], points_px[:, 1]  # column by column: numpy's axis-0 reduction of (N, 2) is slow
    ulo, vlo, uhi, vhi = u.min(), v.min(), u.max(), v.max()
    return (
        math.floor(ulo) - margin,
        math.floor(vlo) - margin,
        math.ceil(uhi) + margin + 1,
        math.ceil(vhi) + margin + 1,
    )


SUPERSAMPLE = 4  # coverage grid of the polygon fills: exact to 1/16 of a pixel's area
_UNIT_OF_BYTE = np.multiply(np.arange(256, dtype=np.uint8), np.float32(1.0 / 255.0), dtype=np.float32)  # byte / 255


def fill_convex(image: np.ndarray, polygons_px: list[np.ndarray], value: float, convex: bool = False) -> None:
    """Blend convex polygons (each (N, 2), px) of one grey ``value`` into ``image``, anti-aliased.

    See :func:`fill_convex_fixed`. ``convex=True`` says the points are already an ordered
    convex outline (e.g. a projected circle), which skips the hull.
    """
    polys = [np.asarray(p, dtype=np.float64) for p in polygons_px if len(p)]
    if not polys or not all(np.all(np.isfinite(p)) for p in polys):
        return
    spans, start = [], 0
    for p in polys:
        spans.append((start, start + len(p)))
        start += len(p)
    points = polys[0] if len(polys) == 1 else np.concatenate(polys)
    fill_convex_fixed(image, np.round(points * 16.0).astype(np.int32), spans, value, convex)


def fill_convex_fixed(
    image: np.ndarray, points_fx: np.ndarray, spans: list[tuple[int, int]], value: float, convex: bool = False
) -> None:
    """:func:`fill_convex` for the polygons ``points_fx[a:b]``, ``(a, b)`` in ``spans`` (increasing),
    of points in 1/16 px fixed point (int32, (N, 2)).

    Each polygon's coverage is rasterised without anti-aliasing on a ``SUPERSAMPLE``× grid
    over its bounding box and area-averaged down (``cv2.INTER_AREA``): exact pixel coverage,
    where OpenCV's ``LINE_AA`` fill would grow every polygon by about half a pixel. Blending
    polygons of one value one after the other is the same as blending their union.
    """
    h, w = image.shape
    kept = []  # (a, b, box) of the polygons in view
    area = 0
    lo_u = lo_v = math.inf
    hi_u = hi_v = 0
    for a, b in spans:
        bu, bv, bw, bh = cv2.boundingRect(points_fx[a:b])  # of the 1/16 px coordinates: floor(min) … floor(max)
        u0, v0 = max((bu >> 4) - 1, 0), max((bv >> 4) - 1, 0)
        u1, v1 = min(((bu + bw - 1) >> 4) + 3, w), min(((bv + bh - 1) >> 4) + 3, h)
        if u0 < u1 and v0 < v1:
            kept.append((a, b, (u0, v0, u1, v1)))
            area += (u1 - u0) * (v1 - v0)
            lo_u, lo_v, hi_u, hi_v = min(lo_u, u0), min(lo_v, v0), max(hi_u, u1), max(hi_v, v1)
    # Polygons near one another (e.g. a row of chambers) are filled into one mask over their
    # common box, which saves the per-polygon calls: the same pixels where each pixel meets one
    # polygon, and where two share a pixel, its exact covered fraction (their union's).
    if len(kept) > 1 and (hi_u - lo_u) * (hi_v - lo_v) <= 1.5 * area:
        box = (int(lo_u), int(lo_v), hi_u, hi_v)  # ints: kept is not empty
        _blend_coverage(image, points_fx, [(a, b) for a, b, _ in kept], box, value, convex)
    else:
        for a, b, box in kept:
            _blend_coverage(image, points_fx, [(a, b)], box, value, convex)


def _blend_coverage(
    image: np.ndarray,
    points_fx: np.ndarray,
    spans: list[tuple[int, int]],
    box: tuple[int, int, int, int],
    value: float,
    convex: bool,
) -> None:
    """Blend the polygons ``points_fx[a:b]`` (1/16 px, int32) into ``image`` within ``box``: fill,
    area-average, blend."""
    k = SUPERSAMPLE
    u0, v0, u1, v1 = box
    mask = np.zeros(((v1 - v0) * k, (u1 - u0) * k), np.uint8)
    # Fine-grid pixel centres sit at (u + 0.5) · k - 0.5, in 1/16 px (16u + 8) · k - 8.
    # OpenCV fills both end pixels of a span: a polygon grows by one fine pixel to the right
    # and down, so we move it back by half of that (4) to keep its centroid exact.
    first = spans[0][0]
    fine = points_fx[first : spans[-1][1]] * k  # every polygon's points at once
    fine += (8 * k - 12 - 16 * k * u0, 8 * k - 12 - 16 * k * v0)
    for a, b in spans:
        pts = fine[a - first : b - first]
        cv2.fillConvexPoly(mask, pts if convex else cv2.convexHull(pts), 255, cv2.LINE_8, 4)
    cover = cv2.resize(mask, (u1 - u0, v1 - v0), None, 0.0, 0.0, cv2.INTER_AREA)
    roi = image[v0:v1, u0:u1]
    blend = np.float32(value) - roi
    blend *= cv2.LUT(cover, _UNIT_OF_BYTE)
    roi += blend


_FIRST = np.zeros(1, np.intp)  # reduceat's one segment: the whole array


def rasterize_convex_parts(
    points_px: np.ndarray,
    spans: list[tuple[int, int]],
    greys: list[int],
    shape: tuple[int, int],
    background_shade: float,
    supersample: int = 4,
) -> tuple[np.ndarray, np.ndarray, tuple[slice, slice]] | None:
    """Coverage and shade of convex parts, drawn in the order of ``spans`` (far first).

    Part ``k`` is the convex hull of ``points_px[a:b]`` for ``(a, b) = spans[k]``, in grey
    ``greys[k]`` (an int, 0–255). The parts are filled without anti-aliasing, nearer over farther, on
    a ``supersample``× grid, whose ``supersample`` × ``supersample`` blocks are then summed
    (exactly, in integers: :func:`_block_sums`): a pixel's coverage is the fraction of its sub-pixels
    that some part covers, and its shade the mean shade of those sub-pixels, both exact to
    1/supersample² of a pixel, with no seams where parts meet (``background_shade`` where
    nothing covers it). Only the parts' bounding box is rasterised: returns ``(coverage,
    shade, (rows, cols))`` for that box, or None when nothing is in view.
    """
    h, w = shape
    pts = np.asarray(points_px, dtype=np.float64)
    # the extremes, which carry any NaN or inf (reduceat: numpy's axis-0 reduction of (N, 2) is slow)
    ulo, vlo = np.minimum.reduceat(pts, _FIRST)[0].tolist()
    uhi, vhi = np.maximum.reduceat(pts, _FIRST)[0].tolist()
    if not (math.isfinite(ulo) and math.isfinite(vlo) and math.isfinite(uhi) and math.isfinite(vhi)):
        return None
    u0, v0 = max(math.floor(ulo) - 1, 0), max(math.floor(vlo) - 1, 0)
    u1, v1 = min(math.ceil(uhi) + 2, w), min(math.ceil(vhi) + 2, h)
    if u0 >= u1 or v0 >= v1:
        return None
    bw, bh = u1 - u0, v1 - v0
    # supersampled pixel centres sit at (u + 0.5) · s - 0.5; 4 fractional bits (shift=4); the
    # 4/16 is fill_convex_fixed's centring of OpenCV's inclusive spans (in place: the same roundings)
    fine = np.subtract(pts, (u0, v0))
    fine += 0.5
    fine *= supersample
    fine -= 0.5
    fine *= 16.0
    fine -= 4.0
    fine = np.rint(fine, out=fine).astype(np.int32)
    # Sub-pixels hold their part's grey, 0 where no part is; were a grey 0 itself, they hold
    # 1 + the index of their part's grey among those used, mapped back to greys afterwards.
    labels = greys if min(greys, default=1) > 0 else None
    if labels is None:
        levels = sorted(set(greys))
        labels = [levels.index(g) + 1 for g in greys]
    # the labels' grid stacked over the covered sub-pixels' (0/1): one block sum takes both
    rows = bh * supersample
    grids = np.zeros((2 * rows, bw * supersample), np.uint8)
    grid = grids[:rows]
    fill, hull = cv2.fillConvexPoly, cv2.convexHull
    for (a, b), label in zip(spans, labels):
        fill(grid, hull(fine[a:b]), label, cv2.LINE_8, 4)
    cv2.threshold(grid, 0, 1, cv2.THRESH_BINARY, dst=grids[rows:])
    if labels is not greys:
        cv2.LUT(grid, np.array([0, *levels, *[0] * (255 - len(levels))], np.uint8), dst=grid)
    sums = _block_sums(grids, supersample)
    total, covered = sums[:bh], sums[bh:]  # Σ grey over the covered sub-pixels; their count
    shade = np.full((bh, bw), np.float32(background_shade))
    np.divide(total, covered, out=shade, where=covered > 0)
    covered *= np.float32(1.0 / (supersample * supersample))
    return covered, shade, (slice(v0, v1), slice(u0, u1))


def _block_sums(grid: np.ndarray, k: int) -> np.ndarray:
    """Sums (float32, (H/k, W/k)) of the ``k`` × ``k`` blocks of a uint8 image, exact (integers)."""
    h, w = grid.shape
    # A block row's k rows added (≤ 255 k, exact in uint16 for k ≤ 257), then each run of k
    # columns: half the memory traffic of an integral image of the whole grid.
    rows = np.add.reduce(grid.reshape(h // k, k, w), axis=1, dtype=np.uint16)
    # the blocks' sums, ≤ 255 k² < 2²⁴ (k ≤ 256): exact in float32
    return cv2.reduce(rows.reshape(-1, k), 1, cv2.REDUCE_SUM, dtype=cv2.CV_32F).reshape(h // k, w // k)


# --------------------------------------------------------------------------- textures


def smooth_noise(
    rng: np.random.Generator, shape: tuple[int, int], sigmas_px: tuple[float, ...], weights: tuple[float, ...]
) -> np.ndarray:
    """Zero-mean, unit-std random field (H, W): Gaussian-blurred white noise at several scales."""
    field = np.zeros(shape, np.float32)
    for sigma, weight in zip(sigmas_px, weights):
        layer = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), sigma)
        field += np.float32(weight) * layer / max(float(layer.std()), 1e-9)
    return (field - field.mean()) / max(float(field.std()), 1e-9)
