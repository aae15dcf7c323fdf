//! The service's state and every operation on it, synchronous and free of HTTP: the routes
//! ([`super::routes`]) parse a request, call one method here on a blocking thread and turn
//! its result or [`RequestError`] into JSON.
//!
//! * **Recognition in parallel.** The core's `Agent::ask` describes a view into each
//!   member's query buffer, so it needs the agent mutably. The service keeps a pool of
//!   recognisers, one agent each (as many as there are workers), built from the latest saved
//!   memory bytes (a [`Snapshot`]); a recogniser whose copy is older than the snapshot reloads
//!   the snapshot's bytes before it answers. Deep members share one loaded model through the
//!   [`Context`]. A memory in self-supervised mode changes when asked (an unknown view founds
//!   a category), so there every question is a change.
//! * **Changes in series, on disk before the reply.** Teach, correct, forget and rename hold
//!   the service's writer mutex and the memory file's lock ([`MemoryFileLock`], the lock
//!   `lense teach` holds) across read–modify–write. Under the lock the file is read again
//!   when it is not the one the service last saw (its device, inode, size and time differ),
//!   so a `lense teach` that ran in between is kept; the new state is then replaced
//!   atomically and only then published and acknowledged. A failed change publishes
//!   nothing and makes the next change read the file again.
//! * **Recent items.** Every view or frame asked about is kept (the last [`RECENT`]) with its
//!   objects' views, so a person or program can teach "object 2 of frame 17" by reference;
//!   the last [`HISTORY`] questions and answers are kept for the teaching page.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError, RwLock};
use std::time::Duration;

use lense_core::{AgentConfig, Point, learning::persist::SavedState};
use serde::Serialize;

use crate::agent::{self, MemoryFileError, RecognitionReport, ViewAgent, memory_file};
use crate::file_guard::MemoryFileLock;
use crate::io::{self, PointCloud};
use crate::label_check::check_label;
use crate::representation::Context;
use crate::scene::{self, Frame};
use crate::view_limits;

/// Recent views and frames kept for teaching by reference.
pub const RECENT: usize = 8;
/// Questions and answers kept for the teaching page.
pub const HISTORY: usize = 20;
/// The most points one object view may have; larger clouds are refused (a dense view is
/// downsampled first, [`view_limits`], but building its voxel grid costs memory per point).
pub const MAX_VIEW_POINTS: usize = 2_000_000;

/// What a service is started with.
#[derive(Debug)]
pub struct Options {
    /// The memory file (created by the first teach with [`agent::DEFAULT_MEMBERS`]).
    pub memory: PathBuf,
    /// Models of the memory's deep members and the embedding cache.
    pub context: Context,
    /// How long a change waits for another writer of the memory file.
    pub lock_timeout: Duration,
    /// Recognisers working at once (agents kept in memory).
    pub workers: usize,
    /// Voxel leaf, metres, of the object views `POST /v1/scene` cuts from a frame
    /// ([`scene::view::object_view`]; `lense scene --voxel`, which taught them, uses the same
    /// default).
    pub voxel_m: f32,
}

/// Why a request failed: its HTTP status and a message naming the problem.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RequestError {
    /// The HTTP status code (4xx: the request; 5xx: the service).
    pub status: u16,
    /// What went wrong, for the JSON `error` field.
    pub message: String,
}

impl RequestError {
    /// 400: the request is malformed.
    pub fn bad(message: impl Into<String>) -> Self {
        Self::with(400, message)
    }
    /// 404: it names something that does not exist.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::with(404, message)
    }
    /// A request error with this status.
    pub fn with(status: u16, message: impl Into<String>) -> Self {
        RequestError {
            status,
            message: message.into(),
        }
    }
    /// The memory file could not be read, rebuilt or written: the service's problem (500),
    /// except a lock another writer holds too long (503: try again).
    fn memory(e: MemoryFileError) -> Self {
        let busy = matches!(&e, MemoryFileError::Io { cause, .. }
            if cause.kind() == std::io::ErrorKind::WouldBlock);
        Self::with(if busy { 503 } else { 500 }, e.to_string())
    }
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.status, self.message)
    }
}

/// What identifies one version of the memory file on disk: every atomic replace makes a
/// new inode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct FileIdentity {
    dev: u64,
    ino: u64,
    len: u64,
    modified: Option<std::time::SystemTime>,
}

/// The identity of the file at `path`, `None` when there is none.
fn identity(path: &Path) -> Result<Option<FileIdentity>, RequestError> {
    use std::os::unix::fs::MetadataExt as _;
    match std::fs::metadata(path) {
        Ok(m) => Ok(Some(FileIdentity {
            dev: m.dev(),
            ino: m.ino(),
            len: m.len(),
            modified: m.modified().ok(),
        })),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(cause) => Err(RequestError::memory(MemoryFileError::Io {
            path: path.to_owned(),
            cause,
        })),
    }
}

/// One published state of the memory: what recognisers answer from.
#[derive(Debug)]
struct Snapshot {
    /// Counts publications (0: nothing loaded yet).
    version: u64,
    /// The file these bytes were read from or written to.
    identity: Option<FileIdentity>,
    /// The saved memory, `None` while no memory file exists.
    bytes: Option<Arc<Vec<u8>>>,
    /// Whether asking changes the memory.
    self_supervised: bool,
}

/// The agent that changes are made to, and the file version it holds.
struct Writer {
    agent: Option<ViewAgent>,
    identity: Option<FileIdentity>,
    /// False after a failed change: the next one reads the file again.
    valid: bool,
}

/// A recogniser of the pool: an agent and the snapshot version it holds.
struct Recogniser {
    version: u64,
    agent: ViewAgent,
}

/// A memory's settings, members and categories with their instance counts in every
/// member: `GET /v1/memory`, the fields of `lense memory --json` and two more.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MemorySummary {
    /// The memory file's name (its folder is not shown).
    pub memory: String,
    /// Publications of the memory since the service started.
    pub version: u64,
    /// What the memory holds (empty before the first teach).
    #[serde(flatten)]
    pub contents: memory_file::MemorySummary,
}

/// The summary of a saved memory.
fn summarise(name: String, version: u64, bytes: Option<&[u8]>) -> MemorySummary {
    let contents = bytes
        .and_then(|b| SavedState::parse(b).ok())
        .map_or_else(memory_file::MemorySummary::empty, |state| {
            memory_file::MemorySummary::of(&state)
        });
    MemorySummary {
        memory: name,
        version,
        contents,
    }
}

/// What was asked about: one object view, or a frame segmented into objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ItemKind {
    /// An object view (`POST /v1/recognize`).
    View,
    /// A frame (`POST /v1/scene`).
    Frame,
}

/// A recent view or frame with its objects' answers.
#[derive(Debug, Clone, Serialize)]
pub struct Item {
    /// Its id, to teach its objects by reference (`?item=ID&object=I`).
    pub id: u64,
    /// View or frame.
    pub kind: ItemKind,
    /// Preview width and height in pixels (`GET /v1/items/ID/preview.png`).
    pub size: [usize; 2],
    /// Its objects, 1-based.
    pub objects: Vec<ItemObject>,
    #[serde(skip)]
    preview: Arc<Vec<u8>>,
}

/// One object of an [`Item`].
#[derive(Debug, Clone, Serialize)]
pub struct ItemObject {
    /// 1-based index.
    pub index: usize,
    /// Points of its view.
    pub points: usize,
    /// Its pixels in the preview, `[left, top, right, bottom]` (inclusive).
    pub bbox: [usize; 4],
    /// The answer when it was asked about.
    pub recognition: RecognitionReport,
    /// The voxel downsampling that bounded its cost, if any ([`view_limits`]).
    pub downsampled: Option<String>,
    #[serde(skip)]
    view: Arc<Vec<Point>>,
}

/// One question or change and its answer, for the teaching page.
#[derive(Debug, Clone, Serialize)]
pub struct HistoryEntry {
    /// Counts entries since the service started.
    pub seq: u64,
    /// What was asked or done (`recognize item 3`, `teach mug`).
    pub question: String,
    /// The answer (`mug`, `unknown`, `stored`, or the error).
    pub answer: String,
}

/// The recent items and the history.
#[derive(Debug, Default)]
struct Recent {
    next_id: u64,
    items: VecDeque<Item>,
    history: VecDeque<HistoryEntry>,
    next_seq: u64,
}

/// What `GET /v1/recent` answers.
#[derive(Debug, Clone, Serialize)]
pub struct RecentSummary {
    /// Recent items, newest first.
    pub items: Vec<Item>,
    /// Recent questions and answers, newest first.
    pub history: Vec<HistoryEntry>,
}

/// The answer to a change.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChangeReport {
    /// What was done (`taught`, `corrected`, `forgot`, `renamed`).
    pub done: &'static str,
    /// The category, as it is named now.
    pub label: String,
    /// Instances added (teach, correct) or removed (forget), over all members.
    pub instances: usize,
    /// The memory's publication after the change (as in `GET /v1/memory`).
    pub version: u64,
    /// The voxel downsampling that bounded the taught view's cost, if any.
    pub downsampled: Option<String>,
}

/// The answer to `POST /v1/recognize`: the item, then the recognition's fields.
#[derive(Debug, Clone, Serialize)]
pub struct ViewAnswer {
    /// The item id, to teach this view by reference.
    pub item: u64,
    /// The recognition (`label`, `votes`, `distance`, `members`).
    #[serde(flatten)]
    pub recognition: RecognitionReport,
    /// The voxel downsampling that bounded its cost, if any.
    pub downsampled: Option<String>,
}

/// The view a teach or correct stores: a cloud in the body, or an object of a recent item.
#[derive(Debug)]
pub enum Lesson<'a> {
    /// A PCD or PLY body.
    Body(&'a [u8]),
    /// Object `object` (1-based) of recent item `item`.
    Object {
        /// The item id.
        item: u64,
        /// The object's 1-based index.
        object: usize,
    },
}

/// The service: the memory, its recognisers, the recent items, and the event channel.
pub struct Service {
    options: Options,
    name: String,
    writer: Mutex<Writer>,
    snapshot: RwLock<Arc<Snapshot>>,
    pool: Mutex<Vec<Option<Recogniser>>>,
    returned: Condvar,
    recent: Mutex<Recent>,
    events: tokio::sync::broadcast::Sender<String>,
}

/// Locks `m`, recovering the data of a thread that panicked while holding it (every
/// structure here is valid between statements).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Service {
    /// Starts the service on `options.memory`: loads it when it exists (errors name the
    /// file), else starts empty (the first teach creates it).
    pub fn new(options: Options) -> Result<Self, RequestError> {
        let name = options
            .memory
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let workers = options.workers.max(1);
        let service = Service {
            name,
            writer: Mutex::new(Writer {
                agent: None,
                identity: None,
                valid: false,
            }),
            snapshot: RwLock::new(Arc::new(Snapshot {
                version: 0,
                identity: None,
                bytes: None,
                self_supervised: false,
            })),
            pool: Mutex::new((0..workers).map(|_| None).collect()),
            returned: Condvar::new(),
            recent: Mutex::new(Recent::default()),
            events: tokio::sync::broadcast::Sender::new(64),
            options,
        };
        {
            let mut writer = lock(&service.writer);
            service.reload(&mut writer)?;
        }
        Ok(service)
    }

    fn snapshot(&self) -> Arc<Snapshot> {
        Arc::clone(&self.snapshot.read().unwrap_or_else(PoisonError::into_inner))
    }

    /// Reads the memory file again into the writer and publishes it.
    fn reload(&self, writer: &mut Writer) -> Result<(), RequestError> {
        let path = &self.options.memory;
        // Identity first: if the file is replaced while it is read, the next look sees a
        // newer identity and reads it again.
        let id = identity(path)?;
        let bytes = match id {
            Some(_) => Some(agent::memory_file::read_verified(path).map_err(RequestError::memory)?),
            None => None,
        };
        writer.agent = match &bytes {
            Some(b) => Some(
                agent::from_bytes(path, b, &self.options.context).map_err(RequestError::memory)?,
            ),
            None => None,
        };
        writer.identity = id;
        writer.valid = true;
        self.publish(id, bytes, writer.agent.as_ref());
        Ok(())
    }

    fn publish(&self, id: Option<FileIdentity>, bytes: Option<Vec<u8>>, agent: Option<&ViewAgent>) {
        let mut slot = self
            .snapshot
            .write()
            .unwrap_or_else(PoisonError::into_inner);
        *slot = Arc::new(Snapshot {
            version: slot.version + 1,
            identity: id,
            bytes: bytes.map(Arc::new),
            self_supervised: agent.is_some_and(|a| a.config().self_supervised),
        });
        drop(slot);
        self.notify(r#"{"event":"memory"}"#);
    }

    /// Publishes the file again when another program replaced it since it was last seen.
    fn refresh(&self) -> Result<(), RequestError> {
        if self.snapshot().identity == identity(&self.options.memory)? {
            return Ok(());
        }
        let mut writer = lock(&self.writer);
        if self.snapshot().identity != identity(&self.options.memory)? {
            self.reload(&mut writer)?;
        }
        Ok(())
    }

    /// The memory's summary.
    pub fn memory(&self) -> Result<MemorySummary, RequestError> {
        self.refresh()?;
        let snap = self.snapshot();
        Ok(summarise(
            self.name.clone(),
            snap.version,
            snap.bytes.as_deref().map(Vec::as_slice),
        ))
    }

    /// The current publication.
    pub fn version(&self) -> u64 {
        self.snapshot().version
    }

    /// Recognises one view with a recogniser of the pool (or as a change in self-supervised
    /// mode).
    fn ask(&self, view: &[Point]) -> Result<RecognitionReport, RequestError> {
        self.refresh()?;
        let snap = self.snapshot();
        let Some(bytes) = snap.bytes.clone() else {
            return Ok(RecognitionReport::nothing_known());
        };
        if snap.self_supervised {
            return self.change(false, |agent| {
                let r = agent.ask(view).map_err(undescribable)?;
                Ok(RecognitionReport::new(agent, &r))
            });
        }
        let mut slot = {
            let mut pool = lock(&self.pool);
            loop {
                if let Some(slot) = pool.pop() {
                    break slot;
                }
                pool = self
                    .returned
                    .wait(pool)
                    .unwrap_or_else(PoisonError::into_inner);
            }
        };
        let answer = self.ask_with(&mut slot, &snap, &bytes, view);
        lock(&self.pool).push(slot);
        self.returned.notify_one();
        answer
    }

    /// Brings a pool slot to the snapshot and asks it.
    fn ask_with(
        &self,
        slot: &mut Option<Recogniser>,
        snap: &Snapshot,
        bytes: &[u8],
        view: &[Point],
    ) -> Result<RecognitionReport, RequestError> {
        let path = &self.options.memory;
        let stale = slot.as_ref().is_none_or(|r| r.version != snap.version);
        if stale {
            let refreshed = match slot.take() {
                Some(mut r) => r.agent.load(bytes).map(|()| r.agent).map_err(|cause| {
                    MemoryFileError::Invalid {
                        path: path.clone(),
                        cause,
                    }
                }),
                None => agent::from_bytes(path, bytes, &self.options.context),
            };
            *slot = Some(Recogniser {
                version: snap.version,
                agent: refreshed.map_err(RequestError::memory)?,
            });
        }
        let Some(r) = slot.as_mut() else {
            return Err(RequestError::with(500, "no recogniser"));
        };
        let recognition = r.agent.ask(view).map_err(undescribable)?;
        Ok(RecognitionReport::new(&r.agent, &recognition))
    }

    /// Runs `f` on the memory as one change: serialised with every other change of this
    /// service, under the memory file's lock, on the file as it is on disk now; saved
    /// atomically and published before it returns. `create`: a missing memory file starts
    /// as a new memory of [`agent::DEFAULT_MEMBERS`] (otherwise 404).
    fn change<T>(
        &self,
        create: bool,
        f: impl FnOnce(&mut ViewAgent) -> Result<T, RequestError>,
    ) -> Result<T, RequestError> {
        let path = &self.options.memory;
        let mut guard = lock(&self.writer);
        let writer = &mut *guard;
        let file_lock =
            MemoryFileLock::acquire(path, self.options.lock_timeout).map_err(|cause| {
                RequestError::memory(MemoryFileError::Io {
                    path: path.clone(),
                    cause,
                })
            })?;
        if !writer.valid || writer.identity != identity(path)? {
            self.reload(writer)?;
        }
        if writer.agent.is_none() {
            if !create {
                return Err(RequestError::not_found("the memory has no categories yet"));
            }
            let members =
                agent::default_members().map_err(|e| RequestError::with(500, e.to_string()))?;
            let fresh = agent::new_agent(&members, AgentConfig::default(), &self.options.context)
                .map_err(|e| RequestError::with(500, e.to_string()))?;
            writer.agent = Some(fresh);
        }
        let Some(agent) = writer.agent.as_mut() else {
            return Err(RequestError::with(500, "no agent"));
        };
        // From here the agent may be ahead of the file until it is saved: on any failure
        // the next change starts from the file again.
        writer.valid = false;
        let out = f(agent)?;
        let bytes = agent::to_bytes(path, agent).map_err(RequestError::memory)?;
        file_lock.replace(&bytes).map_err(|cause| {
            RequestError::memory(MemoryFileError::Io {
                path: path.clone(),
                cause,
            })
        })?;
        let id = identity(path)?;
        writer.identity = id;
        writer.valid = true;
        self.publish(id, Some(bytes), writer.agent.as_ref());
        Ok(out)
    }

    /// `POST /v1/recognize`: recognises the object cloud in `body` and keeps it as an item.
    pub fn recognize(&self, body: &[u8]) -> Result<ViewAnswer, RequestError> {
        let (cloud, downsampled) = parse_view(body)?;
        let recognition = self.ask(&cloud.points)?;
        let preview = view_preview(&cloud)?;
        let object = ItemObject {
            index: 1,
            points: cloud.points.len(),
            bbox: [
                0,
                0,
                preview.0[0].saturating_sub(1),
                preview.0[1].saturating_sub(1),
            ],
            recognition: recognition.clone(),
            downsampled: downsampled.clone(),
            view: Arc::new(cloud.points),
        };
        let item = self.keep(ItemKind::View, preview, vec![object]);
        self.record(
            format!("recognize view (item {item})"),
            recognition.label_or_unknown().to_owned(),
        );
        Ok(ViewAnswer {
            item,
            recognition,
            downsampled,
        })
    }

    /// `POST /v1/scene`: segments the frame in `body` and recognises every object.
    pub fn scene(&self, body: &[u8]) -> Result<Item, RequestError> {
        let name = Path::new(if body.starts_with(b"ply") {
            "request-body.ply"
        } else {
            "request-body.pcd"
        });
        let frame = Frame::parse(name, body).map_err(|e| RequestError::bad(e.to_string()))?;
        let seg = scene::segment(&frame, &scene::Params::default())
            .map_err(|e| RequestError::with(500, e.to_string()))?;
        let mut objects = Vec::with_capacity(seg.objects.len());
        for object in &seg.objects {
            let view = scene::view::object_view(&frame, object, self.options.voxel_m)
                .map_err(|e| RequestError::bad(format!("object {}: {e}", object.index)))?;
            let recognition = self.ask(&view).map_err(|e| RequestError {
                message: format!("object {}: {}", object.index, e.message),
                ..e
            })?;
            let w = frame.width.max(1);
            let mut bbox = [usize::MAX, usize::MAX, 0, 0];
            for &i in &object.pixels {
                let (u, v) = (i as usize % w, i as usize / w);
                bbox = [
                    bbox[0].min(u),
                    bbox[1].min(v),
                    bbox[2].max(u),
                    bbox[3].max(v),
                ];
            }
            objects.push(ItemObject {
                index: object.index as usize,
                points: view.len(),
                bbox,
                recognition,
                downsampled: None,
                view: Arc::new(view),
            });
        }
        let png = encode_png(&scene::preview::image(&frame, &seg))?;
        let answers: Vec<String> = objects
            .iter()
            .map(|o| format!("{} {}", o.index, o.recognition.label_or_unknown()))
            .collect();
        let id = self.keep(ItemKind::Frame, ([frame.width, frame.height], png), objects);
        self.record(format!("scene (item {id})"), answers.join(", "));
        self.item(id)
    }

    /// `POST /v1/teach` (`corrected == false`) and `POST /v1/correct`: stores the lesson's
    /// view under `label`, on disk before it returns.
    pub fn teach(
        &self,
        label: &str,
        lesson: Lesson<'_>,
        corrected: bool,
    ) -> Result<ChangeReport, RequestError> {
        check_label(label).map_err(|e| RequestError::bad(format!("label `{label}`: {e}")))?;
        let (view, downsampled, source) = match lesson {
            Lesson::Body(body) => {
                let (cloud, downsampled) = parse_view(body)?;
                (Arc::new(cloud.points), downsampled, "a view".to_owned())
            }
            Lesson::Object { item, object } => {
                let it = self.item(item)?;
                let o = it.objects.get(object.wrapping_sub(1)).ok_or_else(|| {
                    RequestError::bad(format!(
                        "item {item} has objects 1..={}, not {object}",
                        it.objects.len()
                    ))
                })?;
                (
                    Arc::clone(&o.view),
                    None,
                    format!("object {object} of item {item}"),
                )
            }
        };
        let done = if corrected { "corrected" } else { "taught" };
        let result = self.change(true, |agent| {
            let members = agent.members().0.len();
            if corrected {
                agent.correct(view.as_slice(), label)
            } else {
                agent.teach(label, &[view.as_slice()])
            }
            .map_err(undescribable)?;
            Ok(members)
        });
        self.record(
            format!(
                "{} {source} as `{label}`",
                if corrected { "correct" } else { "teach" }
            ),
            match &result {
                Ok(_) => "stored".to_owned(),
                Err(e) => e.message.clone(),
            },
        );
        Ok(ChangeReport {
            done,
            label: label.to_owned(),
            instances: result?,
            version: self.version(),
            downsampled,
        })
    }

    /// `DELETE /v1/categories/NAME`: forgets a category and its instances.
    pub fn forget(&self, name: &str) -> Result<ChangeReport, RequestError> {
        let removed = self.change(false, |agent| {
            let id = agent
                .labels()
                .find(name)
                .ok_or_else(|| unknown_category(name))?;
            agent
                .forget_category(id)
                .map_err(|e| RequestError::with(500, e.to_string()))
        });
        self.record(
            format!("forget `{name}`"),
            removed
                .as_ref()
                .map_or_else(|e| e.message.clone(), |n| format!("{n} instances removed")),
        );
        Ok(ChangeReport {
            done: "forgot",
            label: name.to_owned(),
            instances: removed?,
            version: self.version(),
            downsampled: None,
        })
    }

    /// `POST /v1/categories/NAME/rename?to=NEW`.
    pub fn rename(&self, name: &str, to: &str) -> Result<ChangeReport, RequestError> {
        check_label(to).map_err(|e| RequestError::bad(format!("new name `{to}`: {e}")))?;
        let renamed = self.change(false, |agent| {
            let id = agent
                .labels()
                .find(name)
                .ok_or_else(|| unknown_category(name))?;
            if agent.labels().find(to).is_some() {
                return Err(RequestError::with(
                    409,
                    format!("a category `{to}` exists already (forget it first)"),
                ));
            }
            agent
                .rename(id, to)
                .map_err(|e| RequestError::bad(format!("new name `{to}`: {e}")))
        });
        self.record(
            format!("rename `{name}` to `{to}`"),
            renamed
                .as_ref()
                .map_or_else(|e| e.message.clone(), |()| "renamed".to_owned()),
        );
        renamed?;
        Ok(ChangeReport {
            done: "renamed",
            label: to.to_owned(),
            instances: 0,
            version: self.version(),
            downsampled: None,
        })
    }

    /// Keeps an item (dropping the oldest beyond [`RECENT`]); returns its id.
    fn keep(
        &self,
        kind: ItemKind,
        preview: ([usize; 2], Vec<u8>),
        objects: Vec<ItemObject>,
    ) -> u64 {
        let mut recent = lock(&self.recent);
        recent.next_id += 1;
        let id = recent.next_id;
        recent.items.push_front(Item {
            id,
            kind,
            size: preview.0,
            objects,
            preview: Arc::new(preview.1),
        });
        recent.items.truncate(RECENT);
        drop(recent);
        self.notify(&format!(r#"{{"event":"item","id":{id}}}"#));
        id
    }

    /// A recent item.
    pub fn item(&self, id: u64) -> Result<Item, RequestError> {
        lock(&self.recent)
            .items
            .iter()
            .find(|i| i.id == id)
            .cloned()
            .ok_or_else(|| {
                RequestError::not_found(format!(
                    "no recent item {id} (the last {RECENT} views and frames are kept)"
                ))
            })
    }

    /// `POST /v1/items/ID/recognize`: asks about every object of a recent item again (after
    /// a lesson the answers change) and keeps the new answers.
    pub fn reask(&self, id: u64) -> Result<Item, RequestError> {
        let mut item = self.item(id)?;
        for object in &mut item.objects {
            object.recognition = self.ask(&object.view)?;
        }
        let mut recent = lock(&self.recent);
        if let Some(kept) = recent.items.iter_mut().find(|i| i.id == id) {
            kept.objects.clone_from(&item.objects);
        }
        drop(recent);
        let answers: Vec<String> = item
            .objects
            .iter()
            .map(|o| format!("{} {}", o.index, o.recognition.label_or_unknown()))
            .collect();
        self.record(format!("ask again about item {id}"), answers.join(", "));
        Ok(item)
    }

    /// A recent item's preview PNG.
    pub fn preview(&self, id: u64) -> Result<Arc<Vec<u8>>, RequestError> {
        Ok(Arc::clone(&self.item(id)?.preview))
    }

    /// Recent items and history, newest first.
    pub fn recent(&self) -> RecentSummary {
        let recent = lock(&self.recent);
        RecentSummary {
            items: recent.items.iter().cloned().collect(),
            history: recent.history.iter().cloned().collect(),
        }
    }

    fn record(&self, question: String, answer: String) {
        let mut recent = lock(&self.recent);
        recent.next_seq += 1;
        let seq = recent.next_seq;
        recent.history.push_front(HistoryEntry {
            seq,
            question,
            answer,
        });
        recent.history.truncate(HISTORY);
        drop(recent);
        self.notify(r#"{"event":"history"}"#);
    }

    /// A channel that receives every event (`{"event":"item","id":N}`, `memory`,
    /// `history`) from now on (a slow receiver misses the oldest), until it is dropped.
    pub fn subscribe(&self) -> tokio::sync::broadcast::Receiver<String> {
        self.events.subscribe()
    }

    fn notify(&self, event: &str) {
        // No receiver is no error: nobody is watching.
        self.events.send(event.to_owned()).ok();
    }
}

fn unknown_category(name: &str) -> RequestError {
    RequestError::not_found(format!("no category `{name}` in the memory"))
}

/// A view the members cannot describe (too few points, ...) or the agent refused: 422.
fn undescribable(e: crate::representation::RepresentationError) -> RequestError {
    RequestError::with(422, e.to_string())
}

/// Parses a PCD or PLY body (PLY when it starts with `ply`), refuses more than
/// [`MAX_VIEW_POINTS`] points and bounds its density ([`view_limits::bound_density`]).
pub fn parse_view(body: &[u8]) -> Result<(PointCloud, Option<String>), RequestError> {
    if body.is_empty() {
        return Err(RequestError::bad(
            "the request body is empty: send one PCD or PLY object cloud",
        ));
    }
    let name = Path::new(if body.starts_with(b"ply") {
        "request-body.ply"
    } else {
        "request-body.pcd"
    });
    let cloud = io::parse_cloud(name, body).map_err(|e| RequestError::bad(e.to_string()))?;
    if cloud.points.len() > MAX_VIEW_POINTS {
        return Err(RequestError::with(
            413,
            format!(
                "the cloud has {} points, above the service's limit of {MAX_VIEW_POINTS} \
                 for one object view",
                cloud.points.len()
            ),
        ));
    }
    if cloud.points.is_empty() {
        return Err(RequestError::with(422, "the cloud has no valid points"));
    }
    let (cloud, downsampled) = view_limits::bound_density(cloud, view_limits::DEFAULT_MAX_POINTS)
        .map_err(|e| RequestError::with(422, e.to_string()))?;
    Ok((cloud, downsampled.map(|d| d.to_string())))
}

/// The preview of one object view: its points rasterised into a virtual camera
/// ([`Frame::unorganized`]) in their colours, empty pixels white.
fn view_preview(cloud: &PointCloud) -> Result<([usize; 2], Vec<u8>), RequestError> {
    let points: Vec<[f32; 3]> = cloud.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let colours: Vec<[u8; 3]> = cloud.points.iter().map(|p| [p.r, p.g, p.b]).collect();
    let frame = Frame::unorganized(&points, &colours, None)
        .map_err(|e| RequestError::with(422, e.to_string()))?;
    let mut img = image::RgbImage::new(frame.width as u32, frame.height as u32);
    for (px, (p, c)) in img
        .pixels_mut()
        .zip(frame.points.iter().zip(&frame.colours))
    {
        let valid = p.iter().all(|v| v.is_finite());
        *px = image::Rgb(if valid { *c } else { [255, 255, 255] });
    }
    Ok(([frame.width, frame.height], encode_png(&img)?))
}

fn encode_png(img: &image::RgbImage) -> Result<Vec<u8>, RequestError> {
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| RequestError::with(500, format!("encoding the preview: {e}")))?;
    Ok(png)
}
