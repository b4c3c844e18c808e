"""Write the blueprint (.rbl) that tools/rerun-screenshot/shot.sh opens a replay with.

Usage: python3 blueprint.py IN.rrd OUT.rbl        (rerun-sdk==0.36.3)

Layout: on top the whole 3-D scene (both arms, the bar, the desired lemniscate, the bar
centre's path, the transmissions); below, a second 3-D view of the bar's centre only (the
desired lemniscate, the centre's path, the desired point, the centre at every transmission)
seen along +y, and the tracking errors. The time panel follows the newest data, so once the
file is loaded the time cursor stands at the end of the run and both paths are complete;
`world/events` is shown over all time up to the cursor, so every transmission appears.

The cameras are placed from the recording itself (bounds of `world/arm*` and
`world/desired_path`, read with rerun's RrdReader), and the blueprint is saved for the
recording's own application id, so the viewer applies it when both files are opened.
"""

import sys

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.experimental import RrdReader


def points(value, out):
    """Collect every [x, y, z] triple of a nested list (arrow's to_pylist of a 3-D column)."""
    if isinstance(value, list):
        if len(value) == 3 and all(isinstance(v, (int, float)) for v in value):
            out.append(value)
        else:
            for v in value:
                points(v, out)


def bounds(path):
    """Application id and per-entity point clouds of the positional columns of `path`."""
    reader = RrdReader(path)
    recordings = reader.recordings()
    if len(recordings) != 1:
        sys.exit(f"{path}: expected one recording, found {len(recordings)}")
    clouds = {}
    for chunk in reader.store().stream().to_chunks():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.endswith((":strips", ":positions", ":centers")):
                pts = clouds.setdefault(chunk.entity_path, [])
                points(batch.column(name).to_pylist(), pts)
    return recordings[0].application_id, {k: np.array(v) for k, v in clouds.items() if v}


rrd, out = sys.argv[1], sys.argv[2]
app, clouds = bounds(rrd)
for needed in ("/world/arm1", "/world/arm2", "/world/desired_path"):
    if needed not in clouds:
        sys.exit(f"{rrd}: no {needed} (a spatial run with a reference is needed)")

# Whole scene: look at the middle of the arms' bounding box from the front (-y), a little
# above, far enough for its width to fill the view.
arms = np.vstack([clouds[k] for k in clouds if k.startswith("/world/arm")])
lo, hi = arms.min(0), arms.max(0)
mid = 0.5 * (lo + hi)
width = hi[0] - lo[0]
scene_eye = rrb.EyeControls3D(
    kind="Orbital",
    position=[mid[0], mid[1] - 0.40 * width, mid[2] + 0.16 * width],
    look_target=[mid[0], mid[1], mid[2]],
    eye_up=[0.0, 0.0, 1.0],
)

# Bar centre: the desired path and the travelled one, seen along +y.
desired = clouds["/world/desired_path"]
path = np.vstack([desired, clouds.get("/world/object_path", desired)])
plo, phi = path.min(0), path.max(0)
pmid = 0.5 * (plo + phi)
extent = max(phi[0] - plo[0], phi[2] - plo[2])
centre_eye = rrb.EyeControls3D(
    kind="Orbital",
    position=[pmid[0], pmid[1] - 1.2 * extent, pmid[2]],
    look_target=[pmid[0], pmid[1], pmid[2]],
    eye_up=[0.0, 0.0, 1.0],
)

# Every transmission up to the time cursor (the other entities: their latest state).
all_events = rrb.VisibleTimeRanges(
    rrb.VisibleTimeRange(
        "time",
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
)
small = 0.012 * extent  # marker and line sizes for the close-up, in metres

scene = rrb.Spatial3DView(
    name="paper-3d: arms, bar, desired path, transmissions",
    origin="world",
    eye_controls=scene_eye,
    overrides={"world/events": all_events},
)
centre = rrb.Spatial3DView(
    name="bar centre: desired (grey), travelled (red), transmissions (gold)",
    origin="world",
    contents=["world/desired_path", "world/desired", "world/object_path", "world/events"],
    eye_controls=centre_eye,
    line_grid=rrb.LineGrid3D(visible=False),
    overrides={
        "world/events": [all_events, rr.Points3D.from_fields(radii=1.2 * small)],
        "world/desired": rr.Points3D.from_fields(radii=2.0 * small),
        "world/desired_path": rr.LineStrips3D.from_fields(radii=0.8 * small),
        "world/object_path": rr.LineStrips3D.from_fields(radii=0.5 * small),
    },
)
errors = rrb.TimeSeriesView(
    name="tracking error x_d - x_o: px, pz (mm), phi (mrad)", origin="plots/error"
)

blueprint = rrb.Blueprint(
    rrb.Vertical(
        scene,
        rrb.Horizontal(centre, errors, column_shares=[1, 1]),
        row_shares=[1, 1],
    ),
    rrb.BlueprintPanel(state="collapsed"),
    rrb.SelectionPanel(state="collapsed"),
    rrb.TimePanel(timeline="time", play_state="following", state="collapsed"),
)
blueprint.save(app, out)
print(f"blueprint for {app} -> {out}")
