"""The simulator's perturbations: occluders, object defects, a directional light, starts with
part of the object out of view, each drawn by the renderer and placed by its own seed."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import default_params_dict

from pipeline.camera import CameraConfig, SensorModel, StereoRig
from pipeline.config import parse_params
from pipeline.errors import ParamsError
from pipeline.geometry import Pose, displacement_to_pose
from pipeline.perturbations import DefectsConfig, LightingConfig, OccluderConfig, PerturbationConfig, StartConfig
from pipeline.perturbations.lighting import LightStream, nominal_light
from pipeline.perturbations.occluder import place_occluder
from pipeline.perturbations.scene import Conditions, PerturbedScene, perturbed_scene
from pipeline.perturbations.starts import ObjectPoints, pushed_out
from pipeline.render import fill_convex, project
from pipeline.robots.sim import SimRobot
from pipeline.scenes.cylinder_head import CylinderHead, CylinderHeadScene
from pipeline.scenes.points4 import Points4, Points4Scene
from pipeline.scenes.valve import Valve, ValveScene

RIG = StereoRig.from_config(CameraConfig())
CAM = RIG.camera
LEFT = RIG.camera_in_rig("left")
SCENES = {
    "valve": ValveScene(kind="valve"),
    "cylinder_head": CylinderHeadScene(kind="cylinder_head"),
    "points4": Points4Scene(kind="points4"),
}


def occluder_cfg(**kw) -> OccluderConfig:
    base = {
        "seed": 31,
        "fraction": 0.3,
        "shape": "disc",
        "distance_mm": 300.0,
        "grey": 90.0,
        "motion": "fixed",
        "move_start_s": 1.0,
        "move_duration_s": 2.0,
    }
    return OccluderConfig(**{**base, **kw})


def defects_cfg(items, **kw) -> DefectsConfig:
    base = {
        "seed": 3,
        "items": items,
        "scratch_length_mm": 60.0,
        "scratch_width_mm": 3.0,
        "chip_mm": 10.0,
        "stain_diameter_mm": 60.0,
        "stain_contrast": 0.4,
    }
    return DefectsConfig(**{**base, **kw})


def perturbation(**kw) -> PerturbationConfig:
    return PerturbationConfig(**{"occluder": None, "defects": None, "lighting": None, "start": None, **kw})


def at(d, camera="left"):
    return displacement_to_pose(np.asarray(d, dtype=np.float64), 550.0) @ RIG.camera_in_rig(camera)


# --------------------------------------------------------------------------- occluder


@pytest.mark.parametrize(
    "scene_name, fraction", [("valve", 0.1), ("valve", 0.5), ("cylinder_head", 0.3), ("points4", 0.25)]
)
def test_occluder_covers_the_chosen_fraction_of_the_objects_image(scene_name, fraction):
    scene = perturbed_scene(SCENES[scene_name], perturbation(occluder=occluder_cfg(fraction=fraction)), RIG, "p")
    base = scene.base.object_mask(CAM, LEFT)
    seen = scene.object_mask(CAM, LEFT)
    hidden = 1.0 - seen.sum() / base.sum()
    assert hidden == pytest.approx(scene.occluder.covered_fraction, abs=0.01)
    assert fraction <= hidden < fraction + 0.05  # the smallest plate that covers it (a pixel's worth above)
    # the plate is what the camera sees where it stands: its grey, at its depth, in front of the scene
    img, depth = scene.render(CAM, LEFT), scene.depth_mm(CAM, LEFT)
    plate = base & ~seen
    cover = np.zeros(CAM.shape, np.float32)  # the plate's own coverage: where it is whole, the image is its grey
    fill_convex(cover, [project(CAM, LEFT, scene.occluder.outline_mm())[0]], 1.0, convex=True)
    whole = cover > 1.0 - 1e-6
    assert (whole & plate).sum() > 0.5 * plate.sum() and np.all(img[whole] == pytest.approx(90.0, abs=1e-3))
    assert np.all(depth[plate] == pytest.approx(300.0)) and np.all(scene.base.depth_mm(CAM, LEFT)[plate] > 300.0)


def test_occluder_is_fixed_in_the_world_and_moves_against_the_object():
    """A sideways move shifts the plate (300 mm away) about 550/300 × as far as the deck."""
    scene = perturbed_scene(SCENES["cylinder_head"], perturbation(occluder=occluder_cfg(fraction=0.1)), RIG, "p")

    def plate_centre(d):
        _v, u = np.nonzero(np.isfinite(scene.occluder.depth_mm(CAM, at(d))))
        return u.mean()

    shift = plate_centre([0, 0, 0, 0, 0, 0]) - plate_centre([10.0, 0, 0, 0, 0, 0])
    assert shift == pytest.approx(150.0 * 10.0 / 300.0, rel=0.1)  # f · t / Z of the plate, not of the deck (550)


def test_occluder_seed_places_it_and_a_plate_behind_the_scene_is_refused():
    a = place_occluder(occluder_cfg(seed=1), Valve.from_config(SCENES["valve"]), RIG, "p")
    b = place_occluder(occluder_cfg(seed=2), Valve.from_config(SCENES["valve"]), RIG, "p")
    assert np.linalg.norm(a.center_mm - b.center_mm) > 1.0
    with pytest.raises(ParamsError, match=r"perturbations\.x\.occluder\.distance_mm: 450 mm is not in front"):
        place_occluder(
            occluder_cfg(distance_mm=450.0), Valve.from_config(SCENES["valve"]), RIG, "perturbations.x.occluder"
        )


def test_entering_occluder_slides_into_view_on_the_robots_clock():
    cfg = occluder_cfg(motion="entering", move_start_s=1.0, move_duration_s=2.0)
    scene = perturbed_scene(SCENES["valve"], perturbation(occluder=cfg), RIG, "p")
    fixed = perturbed_scene(SCENES["valve"], perturbation(occluder=occluder_cfg()), RIG, "p")
    robot = SimRobot(scene, RIG, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=0)
    covered = []
    for _ in range(8):  # a capture every 0.04 s, a move every 0.5 s
        t = robot._clock_ns * 1e-9
        img = robot.capture().images["left"].astype(np.float32)
        covered.append((t, float((np.abs(img - 90.0) < 1.0).mean())))
        robot.move_relative(displacement_to_pose(np.zeros(6), 550.0))
    base = np.rint(scene.base.render(CAM, LEFT))
    assert covered[0][1] < 0.01 and covered[1][1] < 0.01  # out of view at 0 s and 0.54 s
    inside = [c for t, c in covered if t > 3.0]
    assert inside and all(c == pytest.approx(covered[-1][1]) for c in inside)  # at its place after 3 s
    assert np.array_equal(np.rint(scene.render(CAM, LEFT, None)), np.rint(fixed.render(CAM, LEFT)))
    assert not np.array_equal(base, np.rint(fixed.render(CAM, LEFT)))


# --------------------------------------------------------------------------- defects


def test_cylinder_head_defects_are_drawn_where_their_seed_puts_them():
    cfg = SCENES["cylinder_head"]
    plain = CylinderHead.from_config(cfg)
    centre = Pose.identity()  # a camera at the rig's centre: the view both cameras share, and more
    for item in ("missing_bolt_hole", "scratch", "stain", "chipped_rim"):
        flawed = CylinderHead.from_config(cfg, defects_cfg([item]))
        img, ref = flawed.render(CAM, centre), plain.render(CAM, centre)
        changed = np.abs(img - ref) > 3.0
        assert 2 <= changed.sum() < 0.05 * changed.size, item  # a local flaw, seen at the reference
        if item == "missing_bolt_hole":
            assert np.all(img[changed] > ref[changed])  # deck where a dark hole was
        if item == "scratch":
            assert np.all(img[changed] > ref[changed])  # bare metal
        if item == "stain":
            assert np.all(img[changed] < ref[changed])
        if item == "chipped_rim":  # geometry: the rib's corner is deck now
            d_flawed, d_plain = flawed.depth_mm(CAM, centre), plain.depth_mm(CAM, centre)
            assert np.any((d_plain < 549.0) & np.isclose(d_flawed, 550.0))
    other = CylinderHead.from_config(cfg, defects_cfg(["scratch"], seed=4)).render(CAM, centre)
    assert not np.array_equal(other, CylinderHead.from_config(cfg, defects_cfg(["scratch"])).render(CAM, centre))


def test_valve_defects():
    cfg = SCENES["valve"]
    plain = Valve.from_config(cfg)
    ref = plain.render(CAM, LEFT)
    for item in ("missing_spoke", "chipped_rim", "stain"):
        img = Valve.from_config(cfg, defects_cfg([item], chip_mm=30.0)).render(CAM, LEFT)
        changed = np.abs(img - ref) > 3.0
        if item == "stain":  # the table darker
            assert changed.sum() >= 5 and np.all(img[changed] < ref[changed])
        else:  # the table seen where the spoke, or the rim's piece, was
            assert ((img > 150) & (ref < 100)).sum() >= 5, item
    # the scratch is bright metal on the body, seen from close by
    near = StereoRig.from_config(
        CameraConfig(width_px=256, height_px=256, focal_length_px=900.0, stereo_baseline_mm=0.0)
    ).camera
    pose = displacement_to_pose(np.array([0, 0, 0, 25.0, 10.0, 0]), 550.0)
    a = plain.render(near, pose)
    b = Valve.from_config(cfg, defects_cfg(["scratch"], seed=3, scratch_length_mm=40.0)).render(near, pose)
    assert ((b - a) > 40.0).sum() > 10
    with pytest.raises(ParamsError, match="the valve has no missing_bolt_hole"):
        Valve.from_config(cfg, defects_cfg(["missing_bolt_hole"]))


# --------------------------------------------------------------------------- lighting


def light(azimuth, elevation=40.0, jitter=0.0, seed=0):
    return LightingConfig(
        seed=seed, azimuth_deg=azimuth, elevation_deg=elevation, ambient=0.4, diffuse=0.9, jitter_deg=jitter
    )


def test_a_directional_light_shades_the_cylinder_heads_relief_not_only_its_gain():
    ch = CylinderHead.from_config(SCENES["cylinder_head"])
    pose = at([0, 0, 0, 6.0, -4.0, 0])
    east, west = (ch.render(CAM, pose, nominal_light(light(a))) for a in (0.0, 180.0))
    depth = ch.depth_mm(CAM, pose)
    deck = np.abs(depth - 550.0) < 0.01
    floor = np.abs(depth - 572.0) < 0.01
    # a global gain would scale every pixel alike: here the two lights differ in sign over the relief
    diff = east - west
    assert (diff > 10).sum() > 100 and (diff < -10).sum() > 100
    # shadows: the part of the deck in a rib's shadow, and of each floor in its rim's, moves with the light
    assert (np.abs(diff[deck]) > 10).mean() > 0.02 and (np.abs(diff[floor]) > 10).mean() > 0.2
    # faces turned up away from any shadow get the same light from both sides
    assert np.median(np.abs(diff[deck])) < 1.0


def test_a_directional_light_shades_the_valves_faces_and_leaves_its_back_lit_table():
    valve = Valve.from_config(SCENES["valve"])
    pose = at(np.zeros(6))
    plain = valve.render(CAM, pose)
    east, west = (valve.render(CAM, pose, nominal_light(light(a))) for a in (0.0, 180.0))
    table = ~valve.object_mask(CAM, pose)
    inner = table & (np.abs(plain - east) < 1e-4)
    assert inner.sum() > 0.95 * table.sum()  # the table as it was (bar the valve's rim pixels)
    body = valve.object_mask(CAM, pose)
    assert ((east - west)[body] > 5).sum() > 30 and ((east - west)[body] < -5).sum() > 30


def test_light_jitter_is_drawn_per_capture_from_its_seed_and_the_robots():
    a, b = LightStream(light(30.0, jitter=5.0, seed=1), 7), LightStream(light(30.0, jitter=5.0, seed=1), 7)
    da, db = [a.next().direction for _ in range(3)], [b.next().direction for _ in range(3)]
    assert np.allclose(da, db) and not np.allclose(da[0], da[1])
    other = LightStream(light(30.0, jitter=5.0, seed=2), 7).next().direction
    assert not np.allclose(other, da[0])
    angles = [np.degrees(np.arccos(np.clip(d @ nominal_light(light(30.0)).direction, -1, 1))) for d in da]
    assert all(0.0 < x < 25.0 for x in angles)
    assert np.allclose(LightStream(light(30.0), 7).next().direction, nominal_light(light(30.0)).direction)


def test_a_lit_scene_renders_under_each_captures_light():
    p = perturbation(lighting=light(30.0, jitter=5.0, seed=1))
    scene = perturbed_scene(SCENES["cylinder_head"], p, RIG, "p")
    assert isinstance(scene, PerturbedScene)
    frames = [
        SimRobot(scene, RIG, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=s).capture().images["left"] for s in (5, 5, 6)
    ]
    assert np.array_equal(frames[0], frames[1]) and not np.array_equal(frames[0], frames[2])


# --------------------------------------------------------------------------- starts


@pytest.mark.parametrize("scene_name", ["valve", "cylinder_head"])
def test_starts_are_pushed_until_the_fraction_is_out_of_view(scene_name):
    from pipeline.scenes import build_scene

    points = ObjectPoints(build_scene(SCENES[scene_name]), RIG)
    start = np.array([5.0, -3.0, 4.0, 2.0, -1.0, 3.0])
    for angle in (0.3, 2.0, 4.0):
        moved = pushed_out(points, start, angle, 0.3, 550.0)
        assert points.outside_fraction(moved, 550.0) == pytest.approx(0.3, abs=0.02)
        step = moved - start
        assert np.allclose(step[2:], 0.0) and np.arctan2(step[1], step[0]) % (2 * np.pi) == pytest.approx(angle)
        back = start + 0.95 * step  # a shorter push leaves less out of view
        assert points.outside_fraction(back, 550.0) < 0.3


def test_push_out_follows_its_seed():
    from pipeline.perturbations.starts import push_out_all
    from pipeline.scenes import build_scene

    scene = build_scene(SCENES["valve"])
    starts = [np.zeros(6), np.array([3.0, 0, 0, 0, 0, 0])]
    a = push_out_all(StartConfig(seed=1, outside_fraction=0.2), scene, RIG, starts, 550.0)
    b = push_out_all(StartConfig(seed=1, outside_fraction=0.2), scene, RIG, starts, 550.0)
    c = push_out_all(StartConfig(seed=2, outside_fraction=0.2), scene, RIG, starts, 550.0)
    assert np.allclose(a, b) and not np.allclose(a, c)


# --------------------------------------------------------------------------- params


def test_perturbation_references_are_checked():
    d = default_params_dict()
    d["experiments"]["table3_valve"]["perturbation"] = "fog"
    with pytest.raises(ParamsError, match=r"experiments\.table3_valve\.perturbation: unknown perturbation 'fog'"):
        parse_params(d)
    d = default_params_dict()
    d["experiments"]["table1"]["perturbation"] = "light_moved"
    with pytest.raises(ParamsError, match="the points4 scene has no relief to light"):
        parse_params(d)
    d = default_params_dict()
    d["datasets"]["valve"]["perturbation"] = "defects_cylinder_head"
    with pytest.raises(ParamsError, match="the valve scene has no missing_bolt_hole"):
        parse_params(d)
    d = default_params_dict()
    d["perturbations"]["occluded"]["occluder"]["fraction"] = 1.5
    with pytest.raises(ParamsError, match=r"perturbations\.occluded\.occluder\.fraction"):
        parse_params(d)
    # a dataset's augmentation is checked against its scene the same way
    d = default_params_dict()
    d["datasets"]["valve_robust"]["augment"] = "robust_cylinder_head"
    with pytest.raises(
        ParamsError, match=r"datasets\.valve_robust\.augment: .* the valve scene has no missing_bolt_hole"
    ):
        parse_params(d)
    d = default_params_dict()
    d["datasets"]["points4"]["augment"] = "robust_valve"
    with pytest.raises(ParamsError, match=r"robust_valve\.lighting: the points4 scene has no relief to light"):
        parse_params(d)


def test_nothing_to_perturb_is_the_plain_scene():
    scene = perturbed_scene(SCENES["points4"], perturbation(), RIG, "p")
    assert isinstance(scene, Points4)
    only_starts = perturbed_scene(
        SCENES["points4"], perturbation(start=StartConfig(seed=0, outside_fraction=0.2)), RIG, "p"
    )
    assert isinstance(only_starts, Points4)


# --------------------------------------------------------------------------- acquisition


def test_a_dataset_is_acquired_under_its_perturbation(tmp_path, monkeypatch):
    """``datasets.<d>.perturbation``: the samples (and the reference) under the occluder, their
    poses pushed out of view; the recording says what it was acquired under."""
    from conftest import tiny_params_dict

    from pipeline.recording.reader import read_recording
    from pipeline.stages.acquire import acquire

    d = tiny_params_dict()
    d["datasets"]["valve"].update(train=4, test=2, perturbation="both")
    d["perturbations"]["both"] = {
        **d["perturbations"]["occluded"],
        "start": d["perturbations"]["start_outside"]["start"],
    }
    monkeypatch.chdir(tmp_path)
    rec = read_recording(acquire(parse_params(d), "valve", progress=False))
    made = rec.metadata["params"]["perturbation"]
    assert made["name"] == "both" and made["occluder"]["fraction"] == 0.3
    assert made["occluded_fraction"] == pytest.approx(0.3, abs=0.05)
    ref = rec.reference.images["left"].astype(np.float32)
    assert (np.abs(ref - 90.0) < 8.0).mean() > 0.05  # the plate, at the reference too
    from pipeline.scenes import build_scene

    points = ObjectPoints(build_scene(parse_params(d).scene("valve")), RIG)
    moved = [s for s in rec.samples if s.split in ("train", "test")]  # not the captures about the reference
    assert len(moved) == 6
    for sample in moved:
        assert points.outside_fraction(sample.displacement, 550.0) == pytest.approx(0.3, abs=0.05)
    plain = tiny_params_dict()
    plain["datasets"]["valve"].update(train=4, test=2)
    rec = read_recording(acquire(parse_params(plain), "valve", tmp_path / "plain.mcap", progress=False))
    assert "perturbation" not in rec.metadata["params"]  # an unperturbed recording is as it was


def test_an_experiment_runs_perturbed_with_the_unperturbed_model(trained_points4, monkeypatch):
    """``experiments.<e>.perturbation``: the model trained without it is not refused; the trials
    see the plate over one dot, and the metrics say what they ran under."""
    from conftest import tiny_params_dict

    from pipeline.stages.evaluate import evaluate

    d = tiny_params_dict()
    d["experiments"]["table1"].update(trials=4, ratios=[1], perturbation="occluded_dot")
    monkeypatch.chdir(trained_points4)
    m = evaluate(parse_params(d), "table1", progress=False, workers=1)
    assert m["perturbation"] == {"name": "occluded_dot", "occluded_fraction": 0.25}
    r = m["ratios"]["1"]
    assert sum(r["outcomes"].values()) == 4 and r["started"] == 4 - r["outcomes"]["no_start"]
    d["experiments"]["table1"]["perturbation"] = "unperturbed"
    plain = evaluate(parse_params(d), "table1", progress=False, workers=1)
    assert plain["perturbation"] == {"name": "unperturbed"}
    assert plain["ratios"]["1"]["outcomes"]["converged"] == 4


def test_leaving_occluder_hides_the_start_and_is_gone_later():
    cfg = occluder_cfg(motion="leaving", move_start_s=1.0, move_duration_s=2.0, fraction=0.5)
    scene = perturbed_scene(SCENES["valve"], perturbation(occluder=cfg), RIG, "p")
    hidden = [
        1.0 - scene.object_mask(CAM, LEFT, Conditions(t, None)).sum() / scene.base.object_mask(CAM, LEFT).sum()
        for t in (0.0, 0.9, 2.0, 3.0, 10.0)
    ]
    assert hidden[0] == hidden[1] == pytest.approx(scene.occluder.covered_fraction, abs=0.01)  # (the drawn 48-gon)
    assert 0.0 <= hidden[2] < hidden[1] and hidden[3] == hidden[4] == 0.0
