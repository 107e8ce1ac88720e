"""The paper's published figures (Wells, Venaille & Torras), for the reports to compare against.

Units: mm for translation, degrees for rotation, pixels for the 2-D error.
"""

# Table 1: generalisation test results for 4-point images (100 trials per column).
TABLE1 = {
    "1": {
        "image_error_px": (0.30, 0.07),
        "translation_error_mm": (1.51, 0.55),
        "rotation_error_deg": (0.11, 0.05),
        "movements": (8, 6),
    },
    "2": {
        "image_error_px": (0.30, 0.07),
        "translation_error_mm": (1.50, 0.59),
        "rotation_error_deg": (0.10, 0.05),
        "movements": (7, 5),
    },
    "3": {
        "image_error_px": (0.32, 0.08),
        "translation_error_mm": (1.58, 0.63),
        "rotation_error_deg": (0.10, 0.05),
        "movements": (10, 6),
    },
}

# Tables 2-4: final positioning error per axis, (mean, std), 10 or 15 trials.
TABLE2_VALVE_FOURIER = {
    "tx": (-0.2, 1.7),
    "ty": (-0.6, 2.2),
    "tz": (0.1, 1.2),
    "rx": (-0.2, 1.8),
    "ry": (0.7, 2.1),
    "rz": (0.0, 0.9),
}
TABLE3_VALVE_MOMENTS = {
    "tx": (0.4, 1.6),
    "ty": (-0.3, 2.0),
    "tz": (0.4, 1.4),
    "rx": (-0.1, 4.0),
    "ry": (0.3, 1.3),
    "rz": (0.1, 0.1),
}
TABLE3_CYLINDER_HEAD_MOMENTS = {
    "tx": (-1.9, 2.9),
    "ty": (-1.4, 3.1),
    "tz": (-1.0, 2.6),
    "rx": (-0.5, 1.8),
    "ry": (-0.7, 1.7),
    "rz": (-0.3, 0.7),
}
TABLE4_CYLINDER_HEAD_CORRELATION = {
    "tx": (0.2, 1.9),
    "ty": (0.1, 2.2),
    "tz": (0.2, 0.1),
    "rx": (0.0, 0.1),
    "ry": (0.0, 0.1),
    "rz": (0.0, 0.1),
}

# Paper values by table and scene, for the per-axis tables (2, 3, 4).
AXIS_TABLES = {
    "table2": {"valve": TABLE2_VALVE_FOURIER},
    "table3": {"valve": TABLE3_VALVE_MOMENTS, "cylinder_head": TABLE3_CYLINDER_HEAD_MOMENTS},
    "table4": {"cylinder_head": TABLE4_CYLINDER_HEAD_CORRELATION},
}
AXIS_TABLE_TITLES = {
    "table2": "Table 2 — final positioning error, Fourier descriptors (paper: 10 trials)",
    "table3": "Table 3 — final positioning error, geometric moments in stereo (paper: 10 trials)",
    "table4": "Table 4 — final positioning error after the fine correction (paper: 15 trials)",
}
