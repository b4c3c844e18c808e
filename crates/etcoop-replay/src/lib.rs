//! # etcoop-replay
//!
//! A 3-D replay of a spatial run as a [rerun](https://rerun.io) recording (`.rrd`, rerun 0.36):
//! [`write_rrd`] turns a run's trace (and the system it ran, for the arm geometry) into a file
//! the rerun viewer of the same version opens (`rerun out.rrd`); [`read_rrd`] loads a file back
//! with rerun's own decoder and chunk layer and summarises what it holds (the test of the
//! writer, and a check a user can run).
//!
//! Only rerun's data layer is used: the archetypes (`re_sdk_types`), the chunk layer
//! (`re_chunk`) and the `.rrd` encoder and decoder (`re_log_encoding`, the encoder `re_sdk`'s
//! file sink writes with). `re_sdk` itself is left out: even without default features it pulls
//! image and video codecs, an MCAP importer, a gRPC client and C builds of zstd and lz4
//! (100 more crates). The crate stands alone so that the default build of etcoop stays
//! light; `cargo test --workspace` builds and tests it.
//!
//! ## What a recording holds
//! One timeline, `time` (simulated seconds), one step per trace row. Entities (world frame of
//! the simulation: metres, z up, gravity along −z):
//!
//! | entity | archetype | when |
//! |---|---|---|
//! | `world` | `ViewCoordinates` right-handed, z up | static |
//! | `world/arm{i}` | `LineStrips3D`: base → joint points → tool point ([`etcoop_model::spatial::scene::arm_skeleton`]) | every row |
//! | `world/arm{i}/joints` | `Points3D` at the joint points | every row |
//! | `world/object` | `Boxes3D` at the object's pose (centre, size, quaternion) | every row |
//! | `world/object_path` | `LineStrips3D`: the centre's path so far | every row |
//! | `world/desired` | `Points3D` at the desired centre `(p_x,d, p_y(0), p_z,d)` | every row (runs with a reference) |
//! | `world/desired_path` | `LineStrips3D`: the whole desired path | static |
//! | `world/events` | `Points3D` at the object's centre | at every transmission |
//! | `events` | `TextLog` "transmission k (Δt = … s)" | at every transmission |
//! | `plots/transmissions` | `Scalars`: transmissions so far | every row |
//! | `plots/inter_event_s` | `Scalars`: time since the previous transmission, s | at every transmission but the first |
//! | `plots/error/{px,pz,phi}` | `Scalars`: `e = x_d − x_o` in mm, mm, mrad | every row (runs with a reference) |
//!
//! One chunk per entity (all its rows), after a `SetStoreInfo` message.
//!
//! ## Reproducible bytes
//! The same run gives the same file, byte for byte, in one process or in two (tests
//! `replay.rs`, and `encode`'s unit test). Nothing in it comes from the clock, a random source
//! or the process: row and chunk ids are rerun TUIDs built from a fixed epoch
//! ([`ID_EPOCH_NANOS`]) and a counter, the recording id is derived from the application id,
//! the store info carries no time (only the application, recording id, source
//! `etcoop-replay` and rerun's version), and the chunks are built and encoded in order on one
//! thread. rerun's chunk encoding is deterministic (columns sorted; arrow writes schema
//! metadata sorted by key; LZ4 is a pure function). Its footer was not: the RRD manifest's
//! recording schema comes out of a `std` `HashMap` in random order, so `write_rrd` builds that
//! footer itself, with rerun's own manifest builder, and sorts the schema's fields (`encode`).
//! The file is otherwise what rerun's `Encoder` writes, byte for byte up to the footer.
#![warn(missing_docs)]

use etcoop_model::spatial::scene::arm_skeleton;
use etcoop_model::spatial::se3::Vec3;
use etcoop_model::spatial::SpatialSystem;
use etcoop_sim::trace::Trace;
use re_chunk::{Chunk, ChunkBuilder, ChunkId, RowId, TimePoint, Timeline};
use re_log_types::{LogMsg, SetStoreInfo, StoreId, StoreInfo, StoreKind, StoreSource};
use re_sdk_types::archetypes::{
    Boxes3D, LineStrips3D, Points3D, Scalars, TextLog, ViewCoordinates,
};
use re_sdk_types::components::{
    Color, LineStrip3D, Position3D, RotationQuat, Scalar, Text, Translation3D,
};
use re_sdk_types::datatypes::Quaternion;
use re_sdk_types::AsComponents;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// What can go wrong writing or reading a replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The trace lacks a column the replay needs.
    #[error("trace has no column `{0}` (a spatial run's trace is needed: docs/outputs.md)")]
    MissingColumn(String),
    /// The trace and the system disagree.
    #[error("trace and system disagree: {0}")]
    Mismatch(String),
    /// rerun refused to build or encode a chunk.
    #[error("rerun recording: {0}")]
    Recording(String),
    /// The file could not be written.
    #[error("writing {path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
    /// The file could not be read.
    #[error("reading {path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
}

/// Name of the replay's timeline (simulated seconds, a rerun duration timeline).
pub const TIMELINE: &str = "time";

/// The time part of every row and chunk id (2026-01-01T00:00:00Z in ns since the Unix epoch):
/// ids are `(epoch, counter)` TUIDs, not wall-clock ones, so that recordings are reproducible.
pub const ID_EPOCH_NANOS: u64 = 1_767_225_600_000_000_000;

/// Counts of what [`write_rrd`] logged.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReplayStats {
    /// Time steps (trace rows).
    pub frames: usize,
    /// Transmissions (sum of the trace's `sent` column).
    pub events: usize,
    /// Rows with at least one transmission (the triggering instants).
    pub event_rows: usize,
    /// Size of the file, bytes.
    pub bytes: usize,
}

fn col(trace: &Trace, name: &str) -> Result<usize, ReplayError> {
    trace
        .col_index(name)
        .ok_or_else(|| ReplayError::MissingColumn(name.to_string()))
}

fn f3(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn rec_err(e: impl std::fmt::Display) -> ReplayError {
    ReplayError::Recording(e.to_string())
}

/// Colour of arm `i` (the report's palette order: blue, orange, green, …).
fn arm_color(i: usize) -> Color {
    const C: [[u8; 3]; 4] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [148, 103, 189],
    ];
    let [r, g, b] = C[i % C.len()];
    Color::from_rgb(r, g, b)
}

/// The recording being built: one chunk builder per (entity, static?) in first-use order,
/// deterministic ids.
struct Recorder {
    store_id: StoreId,
    builders: Vec<(String, bool, Option<ChunkBuilder>)>,
    next_row: u64,
}

impl Recorder {
    /// A recording for `application` (rerun's rules: not empty; characters other than ASCII
    /// letters, digits and ` _-[]:` are replaced by `-` and a hash is appended).
    fn new(application: &str) -> Result<Self, ReplayError> {
        let app = re_log_types::ApplicationId::try_from(application.to_string())
            .map_err(|e| ReplayError::Mismatch(format!("application id `{application}`: {e}")))?;
        Ok(Self {
            store_id: StoreId::new(StoreKind::Recording, app, format!("etcoop:{application}")),
            builders: Vec::new(),
            next_row: 0,
        })
    }

    fn tuid(inc: u64) -> u128 {
        (u128::from(ID_EPOCH_NANOS) << 64) | u128::from(inc)
    }

    /// Log `arch` at `entity`, at `time_ns` on [`TIMELINE`] (`None`: static).
    fn log(&mut self, entity: &str, time_ns: Option<i64>, arch: &dyn AsComponents) {
        let is_static = time_ns.is_none();
        let timepoint = match time_ns {
            Some(t) => TimePoint::default().with(Timeline::new_duration(TIMELINE), t),
            None => TimePoint::default(),
        };
        let row_id = RowId::from_u128(Self::tuid(self.next_row));
        self.next_row += 1;
        let k = match self
            .builders
            .iter()
            .position(|(e, s, _)| e == entity && *s == is_static)
        {
            Some(k) => k,
            None => {
                // Chunk ids live in the upper half of the counter range.
                let id = ChunkId::from_u128(Self::tuid((1 << 63) + self.builders.len() as u64));
                self.builders.push((
                    entity.to_string(),
                    is_static,
                    Some(Chunk::builder_with_id(id, entity)),
                ));
                self.builders.len() - 1
            }
        };
        let slot = &mut self.builders[k].2;
        *slot = slot
            .take()
            .map(|b| b.with_archetype(row_id, timepoint, arch));
    }

    /// The recording's store id and messages: its store info, then one chunk per builder.
    fn finish(self) -> Result<(StoreId, Vec<LogMsg>), ReplayError> {
        let store_id = self.store_id;
        let info = StoreInfo::new(
            store_id.clone(),
            StoreSource::Other("etcoop-replay".to_string()),
        );
        let mut msgs = vec![LogMsg::SetStoreInfo(SetStoreInfo {
            row_id: *RowId::from_u128(Self::tuid(1 << 62)),
            info,
        })];
        for (_, _, b) in self.builders.into_iter() {
            let Some(b) = b else { continue };
            let chunk = b.build().map_err(rec_err)?;
            msgs.push(LogMsg::ArrowMsg(
                store_id.clone(),
                chunk.to_arrow_msg().map_err(rec_err)?,
            ));
        }
        Ok((store_id, msgs))
    }
}

/// Encode `msgs` (one recording, `store_id`) as rerun's `.rrd` encoder does with its default
/// options (protobuf, LZ4-compressed chunks, the RRD footer), but with a reproducible footer.
///
/// `Encoder::finish` builds the footer's RRD manifest with `RrdManifestBuilder`, whose recording
/// schema (`sorbet_schema`, one field per column) comes out of a `std` `HashMap`
/// (`re_sorbet::SchemaBuilder::build`) in an order that changes with every map's random hash
/// keys: two writes of the same messages, even in one process, differed in that order and
/// nothing else. So the messages go through the encoder's own transport path
/// (`append_transport_without_footer`, which reports each message's byte span and
/// uncompressed size, exactly what `Encoder::append` feeds its manifest), the manifest is built
/// by the same `RrdManifestBuilder` from the same chunk batches, its schema's fields are sorted
/// (the order rerun's own `compute_sorbet_schema_sha256` hashes them in, so the hash is
/// unchanged), and `finish_with_custom_footer` writes it out as `finish` would.
fn encode(store_id: &StoreId, msgs: &[LogMsg]) -> Result<Vec<u8>, ReplayError> {
    use re_log_encoding::{
        CrateVersion, Encoder, EncodingOptions, RrdFooter, RrdManifestBuilder, ToTransport as _,
    };
    let options = EncodingOptions::PROTOBUF_COMPRESSED;
    let mut enc = Encoder::new_eager(CrateVersion::LOCAL, options, Vec::new()).map_err(rec_err)?;
    // Like the encoder's own footer state: a manifest only once the recording has a chunk.
    let mut manifest: Option<RrdManifestBuilder> = None;
    for m in msgs {
        let transport = m.to_transport(options.compression).map_err(rec_err)?;
        // SAFETY (a contract, not memory safety): the message was encoded with the encoder's
        // own compression, so the stream stays readable. This disables the encoder's footer;
        // ours is written below.
        #[allow(unsafe_code)]
        let (span, uncompressed) =
            unsafe { enc.append_transport_without_footer(&transport) }.map_err(rec_err)?;
        if let LogMsg::ArrowMsg(id, arrow) = m {
            if id != store_id {
                return Err(ReplayError::Recording(format!(
                    "chunk of store {id:?} in the recording of {store_id:?}"
                )));
            }
            // What `Encoder::append` does: the chunk batch as the decoder will see it.
            let batch = re_sorbet::ChunkBatch::try_from(&arrow.batch).map_err(rec_err)?;
            manifest
                .get_or_insert_with(RrdManifestBuilder::default)
                .append(&batch, span, uncompressed)
                .map_err(rec_err)?;
        }
    }
    let mut footer = RrdFooter::default();
    if let Some(manifest) = manifest {
        let mut raw = manifest.build(store_id.clone()).map_err(rec_err)?;
        let mut fields = raw.sorbet_schema.fields().to_vec();
        fields.sort();
        raw.sorbet_schema = re_chunk::external::arrow::datatypes::Schema::new_with_metadata(
            fields,
            raw.sorbet_schema.metadata().clone(),
        );
        footer.manifests.insert(store_id.clone(), raw);
    }
    // SAFETY (a contract): the footer indexes exactly the chunks appended above, at the byte
    // spans the encoder reported; the encoder's own footer is off (see above).
    #[allow(unsafe_code)]
    unsafe { enc.finish_with_custom_footer(&footer) }.map_err(rec_err)?;
    enc.into_inner().map_err(rec_err)
}

fn nanos(t: f64) -> i64 {
    (t * 1e9).round() as i64
}

/// Write the replay of a spatial run to `path` (`application` names it in the viewer).
/// `system` is the system that ran (its arms' geometry draws the skeletons from the trace's
/// joint columns `q{a}_{j}`); `trace` a spatial trace (the columns of
/// `spatial_trace_columns` in etcoop-sim: `t, px, py, pz, quat_w … quat_z`,
/// `sent`, and `pxd, pzd, epx, epz, ephi` when the run had a reference).
pub fn write_rrd(
    path: &Path,
    application: &str,
    system: &SpatialSystem,
    trace: &Trace,
) -> Result<ReplayStats, ReplayError> {
    let (store_id, msgs, mut stats) = record(application, system, trace)?;
    let bytes = encode(&store_id, &msgs)?;
    stats.bytes = bytes.len();
    std::fs::write(path, &bytes).map_err(|e| ReplayError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(stats)
}

/// The recording of a run as rerun log messages (what [`write_rrd`] encodes), with its store id.
fn record(
    application: &str,
    system: &SpatialSystem,
    trace: &Trace,
) -> Result<(StoreId, Vec<LogMsg>, ReplayStats), ReplayError> {
    let ct = col(trace, "t")?;
    let cp = [col(trace, "px")?, col(trace, "py")?, col(trace, "pz")?];
    let cq = [
        col(trace, "quat_w")?,
        col(trace, "quat_x")?,
        col(trace, "quat_y")?,
        col(trace, "quat_z")?,
    ];
    let cs = col(trace, "sent")?;
    let mut cj = Vec::new();
    for (a, arm) in system.arms.iter().enumerate() {
        let cols = (0..arm.dof())
            .map(|j| col(trace, &format!("q{}_{}", a + 1, j + 1)))
            .collect::<Result<Vec<_>, _>>()?;
        cj.push(cols);
    }
    if trace
        .col_index(&format!("q{}_1", system.n_arms() + 1))
        .is_some()
    {
        return Err(ReplayError::Mismatch(format!(
            "the trace has more than the system's {} arms",
            system.n_arms()
        )));
    }
    for (a, arm) in system.arms.iter().enumerate() {
        if trace
            .col_index(&format!("q{}_{}", a + 1, arm.dof() + 1))
            .is_some()
        {
            return Err(ReplayError::Mismatch(format!(
                "arm {} has {} joints in the system, more in the trace",
                a + 1,
                arm.dof()
            )));
        }
    }
    let reference = match (
        trace.col_index("pxd"),
        trace.col_index("pzd"),
        trace.col_index("epx"),
        trace.col_index("epz"),
        trace.col_index("ephi"),
    ) {
        (Some(a), Some(b), Some(c), Some(d), Some(e)) => Some((a, b, [c, d, e])),
        _ => None,
    };
    // The columns read (all must be finite).
    let mut used: Vec<usize> = vec![ct, cs];
    used.extend(cp.iter().chain(&cq).chain(cj.iter().flatten()));
    if let Some((a, b, e)) = reference {
        used.extend([a, b]);
        used.extend(e);
    }
    let mut rec = Recorder::new(application)?;
    let n = trace.nrows();
    let half = system.object.size.map(|s| (0.5 * s) as f32);
    let y0 = if n > 0 { trace.row(0)[cp[1]] } else { 0.0 };
    rec.log("world", None, &ViewCoordinates::RIGHT_HAND_Z_UP());
    if let Some((cxd, czd, _)) = reference {
        let path: Vec<[f32; 3]> = (0..n)
            .map(|r| {
                let row = trace.row(r);
                [row[cxd] as f32, y0 as f32, row[czd] as f32]
            })
            .collect();
        rec.log(
            "world/desired_path",
            None,
            &LineStrips3D::new([path])
                .with_colors([Color::from_rgb(120, 120, 120)])
                .with_radii([0.0015f32]),
        );
    }
    let mut data: Vec<_> = system.arms.iter().map(|a| a.data()).collect();
    let mut skeleton = Vec::new();
    let mut q = Vec::new();
    let mut travelled: Vec<[f32; 3]> = Vec::with_capacity(n);
    let mut stats = ReplayStats {
        frames: n,
        ..ReplayStats::default()
    };
    let mut last_event: Option<f64> = None;
    for r in 0..n {
        let row = trace.row(r);
        let t = row[ct];
        if !used.iter().all(|&c| row[c].is_finite()) {
            return Err(ReplayError::Mismatch(format!(
                "row {r} (t = {t} s) holds a non-finite value"
            )));
        }
        let tn = Some(nanos(t));
        for (a, arm) in system.arms.iter().enumerate() {
            q.clear();
            q.extend(cj[a].iter().map(|&c| row[c]));
            arm_skeleton(arm, &mut data[a], &q, &mut skeleton);
            let pts: Vec<[f32; 3]> = skeleton.iter().map(f3).collect();
            let name = format!("world/arm{}", a + 1);
            rec.log(
                &name,
                tn,
                &LineStrips3D::new([pts.clone()])
                    .with_colors([arm_color(a)])
                    .with_radii([0.012f32]),
            );
            rec.log(
                &format!("{name}/joints"),
                tn,
                &Points3D::new(pts[1..pts.len() - 1].to_vec())
                    .with_colors([Color::from_rgb(40, 40, 40)])
                    .with_radii([0.018f32]),
            );
        }
        let centre = [row[cp[0]] as f32, row[cp[1]] as f32, row[cp[2]] as f32];
        // Quaternion (w, x, y, z) in the trace; rerun wants (x, y, z, w).
        let quat = [
            row[cq[1]] as f32,
            row[cq[2]] as f32,
            row[cq[3]] as f32,
            row[cq[0]] as f32,
        ];
        rec.log(
            "world/object",
            tn,
            &Boxes3D::from_centers_and_half_sizes([centre], [half])
                .with_quaternions([RotationQuat(Quaternion::from_xyzw(quat))])
                .with_colors([Color::from_rgb(214, 39, 40)]),
        );
        travelled.push(centre);
        rec.log(
            "world/object_path",
            tn,
            &LineStrips3D::new([travelled.clone()])
                .with_colors([Color::from_rgb(214, 39, 40)])
                .with_radii([0.001f32]),
        );
        if let Some((cxd, czd, ce)) = reference {
            rec.log(
                "world/desired",
                tn,
                &Points3D::new([[row[cxd] as f32, y0 as f32, row[czd] as f32]])
                    .with_colors([Color::from_rgb(120, 120, 120)])
                    .with_radii([0.006f32]),
            );
            for (k, name) in ["px", "pz", "phi"].iter().enumerate() {
                rec.log(
                    &format!("plots/error/{name}"),
                    tn,
                    &Scalars::single(1e3 * row[ce[k]]),
                );
            }
        }
        let sent = row[cs];
        if sent > 0.0 {
            stats.events += sent as usize;
            stats.event_rows += 1;
            let gap = last_event.map(|l| t - l);
            last_event = Some(t);
            let text = match gap {
                Some(g) => format!("transmission {} (Δt = {g:.3} s)", stats.events),
                None => format!("transmission {}", stats.events),
            };
            rec.log("events", tn, &TextLog::new(text));
            rec.log(
                "world/events",
                tn,
                &Points3D::new([centre])
                    .with_colors([Color::from_rgb(255, 215, 0)])
                    .with_radii([0.01f32]),
            );
            if let Some(g) = gap {
                rec.log("plots/inter_event_s", tn, &Scalars::single(g));
            }
        }
        rec.log(
            "plots/transmissions",
            tn,
            &Scalars::single(stats.events as f64),
        );
    }
    let (store_id, msgs) = rec.finish()?;
    Ok((store_id, msgs, stats))
}

/// One row of an entity, as read back: its time on [`TIMELINE`] (`None`: static) and the
/// values of the entity's archetype.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RrdRow {
    /// Time on [`TIMELINE`], s (`None` for static data).
    pub time: Option<f64>,
    /// 3-D points: `Points3D` positions, `Boxes3D` centres, or the `LineStrips3D` strips'
    /// points one strip after the other.
    pub points: Vec<[f32; 3]>,
    /// `Scalars` values.
    pub scalars: Vec<f64>,
    /// `TextLog` texts.
    pub texts: Vec<String>,
}

/// An entity of a recording, as read back.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RrdEntity {
    /// Archetypes logged to it (e.g. `rerun.archetypes.Points3D`).
    pub archetypes: BTreeSet<String>,
    /// Its rows, sorted by time (static rows first).
    pub rows: Vec<RrdRow>,
}

/// What a `.rrd` file holds, as rerun's decoder reads it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RrdContents {
    /// Application id of the recording.
    pub application: String,
    /// Number of log messages.
    pub messages: usize,
    /// The entities by path.
    pub entities: BTreeMap<String, RrdEntity>,
    /// Timeline names.
    pub timelines: BTreeSet<String>,
    /// Smallest and largest time on [`TIMELINE`], s.
    pub time_range: Option<(f64, f64)>,
}

impl RrdContents {
    /// Rows logged to `entity` (0 if absent).
    pub fn rows_of(&self, entity: &str) -> usize {
        self.entities.get(entity).map_or(0, |e| e.rows.len())
    }

    /// The entity at `path`, if any.
    pub fn entity(&self, path: &str) -> Option<&RrdEntity> {
        self.entities.get(path)
    }
}

/// The rows of one decoded chunk.
fn chunk_rows(chunk: &Chunk) -> Vec<RrdRow> {
    let times: Option<Vec<f64>> = chunk
        .timelines()
        .iter()
        .find(|(name, _)| name.as_str() == TIMELINE)
        .map(|(_, c)| c.times_raw().iter().map(|&t| t as f64 * 1e-9).collect());
    let mut rows: Vec<RrdRow> = (0..chunk.num_rows())
        .map(|r| RrdRow {
            time: times.as_ref().map(|t| t[r]),
            ..RrdRow::default()
        })
        .collect();
    let ids: Vec<_> = chunk.components_identifiers().collect();
    for id in ids {
        if id == Points3D::descriptor_positions().component {
            for (row, v) in rows.iter_mut().zip(chunk.iter_component::<Position3D>(id)) {
                row.points.extend(v.iter().map(|p| p.0 .0));
            }
        } else if id == Boxes3D::descriptor_centers().component {
            for (row, v) in rows
                .iter_mut()
                .zip(chunk.iter_component::<Translation3D>(id))
            {
                row.points.extend(v.iter().map(|p| p.0 .0));
            }
        } else if id == LineStrips3D::descriptor_strips().component {
            for (row, v) in rows.iter_mut().zip(chunk.iter_component::<LineStrip3D>(id)) {
                for strip in v.iter() {
                    row.points.extend(strip.0.iter().map(|p| p.0));
                }
            }
        } else if id == Scalars::descriptor_scalars().component {
            for (row, v) in rows.iter_mut().zip(chunk.iter_component::<Scalar>(id)) {
                row.scalars.extend(v.iter().map(|s| s.0 .0));
            }
        } else if id == TextLog::descriptor_text().component {
            for (row, v) in rows.iter_mut().zip(chunk.iter_component::<Text>(id)) {
                row.texts.extend(v.iter().map(|s| s.as_str().to_string()));
            }
        }
    }
    rows
}

/// Load `path` with rerun's decoder and chunk layer (the viewer's ingestion path) and read
/// back what it holds (entity paths without rerun's leading `/`). Fails on a file that is not a
/// valid recording of this rerun version, or a truncated one (no footer).
pub fn read_rrd(path: &Path) -> Result<RrdContents, ReplayError> {
    let bad = |m: String| ReplayError::Read {
        path: path.display().to_string(),
        message: m,
    };
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let mut decoder = re_log_encoding::DecoderApp::decode_eager(std::io::BufReader::new(file))
        .map_err(|e| bad(e.to_string()))?;
    let mut out = RrdContents::default();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for msg in decoder.by_ref() {
        let msg = msg.map_err(|e| bad(e.to_string()))?;
        out.messages += 1;
        match &msg {
            LogMsg::SetStoreInfo(info) => {
                out.application = info.info.application_id().to_string();
            }
            LogMsg::ArrowMsg(_, arrow) => {
                let chunk = Chunk::from_arrow_msg(arrow).map_err(|e| bad(e.to_string()))?;
                // rerun prints paths with a leading `/`; keep them as they were logged.
                let path = chunk.entity_path().to_string();
                let entity = out
                    .entities
                    .entry(path.trim_start_matches('/').to_string())
                    .or_default();
                for d in chunk.component_descriptors() {
                    if let Some(a) = &d.archetype {
                        entity.archetypes.insert(a.to_string());
                    }
                }
                entity.rows.extend(chunk_rows(&chunk));
                for (name, column) in chunk.timelines() {
                    out.timelines.insert(name.to_string());
                    if name.as_str() == TIMELINE {
                        let range = column.time_range();
                        // Durations are stored in nanoseconds.
                        lo = lo.min(range.min().as_i64() as f64 * 1e-9);
                        hi = hi.max(range.max().as_i64() as f64 * 1e-9);
                    }
                }
            }
            LogMsg::BlueprintActivationCommand(_) => {}
        }
    }
    // The decoder stops quietly at the end of the bytes; a finished stream ends with its
    // footer (the RRD manifest, what `rerun rrd verify` checks by default).
    let manifests = decoder.rrd_manifests().map_err(|e| bad(e.to_string()))?;
    if manifests.is_empty() {
        return Err(bad(
            "no RRD footer: the stream is truncated or was never finished".to_string(),
        ));
    }
    for e in out.entities.values_mut() {
        e.rows.sort_by(|a, b| {
            a.time
                .unwrap_or(f64::NEG_INFINITY)
                .total_cmp(&b.time.unwrap_or(f64::NEG_INFINITY))
        });
    }
    if lo <= hi {
        out.time_range = Some((lo, hi));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use re_log_encoding::{Decodable as _, MessageHeader, RawRrdManifest, StreamFooter};

    /// rerun's own encoder, its default options and footer (rerun's own write path).
    fn encode_rerun(msgs: &[LogMsg]) -> Vec<u8> {
        let mut enc = re_log_encoding::Encoder::local().unwrap();
        for m in msgs {
            enc.append(m).unwrap();
        }
        enc.finish().unwrap();
        enc.into_inner().unwrap()
    }

    /// Where the footer (its `End` message header) starts.
    fn footer_start(bytes: &[u8]) -> usize {
        let footer = StreamFooter::from_rrd_bytes(bytes).unwrap();
        assert_eq!(footer.entries.len(), 1);
        footer.entries[0]
            .rrd_footer_byte_span_from_start_excluding_header
            .start as usize
            - MessageHeader::ENCODED_SIZE_BYTES
    }

    /// `encode` writes what rerun's encoder writes, byte for byte up to the footer, and a footer
    /// holding the same manifest (same store, schema hash and chunk index) whose recording
    /// schema lists the same fields, sorted; and it does so every time.
    #[test]
    fn encode_is_rerun_encoder_with_a_sorted_footer_schema() {
        let c = etcoop_scenario::load("paper-3d", &["duration=0.2".to_string()]).unwrap();
        let (out, _) = c.run().unwrap();
        let sys = &c.spatial.as_ref().unwrap().model;
        let (id, msgs, _) = record("etcoop-paper-3d", sys, &out.trace).unwrap();
        let ours = encode(&id, &msgs).unwrap();
        let theirs = encode_rerun(&msgs);
        let start = footer_start(&ours);
        assert_eq!(start, footer_start(&theirs), "chunks of different sizes");
        assert!(ours[..start] == theirs[..start], "chunk bytes differ");

        let mine = RawRrdManifest::from_rrd_bytes(&ours).unwrap();
        let rerun = RawRrdManifest::from_rrd_bytes(&theirs).unwrap();
        let ([mine], [rerun]) = (&mine[..], &rerun[..]) else {
            panic!("{} and {} manifests", mine.len(), rerun.len());
        };
        assert_eq!(mine.store_id, id);
        assert_eq!(mine.store_id, rerun.store_id);
        assert_eq!(mine.sorbet_schema_sha256, rerun.sorbet_schema_sha256);
        assert_eq!(mine.data, rerun.data);
        let names = |m: &RawRrdManifest| -> Vec<String> {
            m.sorbet_schema
                .fields()
                .iter()
                .map(|f| f.name().clone())
                .collect()
        };
        let mut sorted = rerun.sorbet_schema.fields().to_vec();
        sorted.sort();
        assert_eq!(mine.sorbet_schema.fields().to_vec(), sorted);
        assert!(names(mine).windows(2).all(|w| w[0] <= w[1]));
        assert!(names(mine).len() > 10, "{:?}", names(mine));

        // The same messages, encoded again in this process: the same bytes.
        assert!(encode(&id, &msgs).unwrap() == ours);
    }
}
