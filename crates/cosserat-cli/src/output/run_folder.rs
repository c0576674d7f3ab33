//! The run folder written by `cosserat run`:
//!
//! ```text
//! DIR/scene.toml              the resolved scene (every default filled in)
//! DIR/frames/frame_00000.ply  mesh frames at the output interval (or .obj)
//! DIR/png/frame_00000.png     rendered frames, coloured by the chosen field, with legend
//! DIR/animation.gif           the PNG frames as a looping animation
//! DIR/metrics.csv             one row per output frame (see [`MetricsRow`]; solver columns of
//!                             implicit and static runs after the fixed ones; probe columns last)
//! DIR/summary.json            status and totals of the run (status "running" while it runs)
//! DIR/checkpoint.bin          the last checkpoint (`cosserat run --resume DIR`)
//! DIR/snapshots.bin           the frames kept for the PNGs/GIF, for a resumed run
//! DIR/run.lock                held while a run writes the folder ([`FolderLock`])
//! ```
//!
//! Every file is written atomically ([`super::atomic`]): a reader sees the previous complete
//! file or the new complete one. Frame `k` in `frames/`, `png/` and row `k` of `metrics.csv`
//! describe the same state.

use std::fmt::Write as _;
use std::fs::{self, File, OpenOptions};
use std::io::{Read as _, Seek as _, Write as _};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};

use super::atomic::write_atomic_bytes;
use super::meshio::format_real;

/// Names of the files the run writes at the top of the folder.
pub const TOP_FILES: [&str; 6] = [
    "scene.toml",
    "metrics.csv",
    "summary.json",
    "animation.gif",
    CHECKPOINT_FILE,
    SNAPSHOT_FILE,
];

/// The checkpoint of a run ([`crate::cmd::run`]).
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// The frames kept for rendering, appended as the run goes (read back by a resumed run).
pub const SNAPSHOT_FILE: &str = "snapshots.bin";

/// The lock file of a run folder ([`FolderLock`]).
pub const LOCK_FILE: &str = "run.lock";

/// A prepared run folder, locked for this process while any clone of it lives.
#[derive(Debug, Clone)]
pub struct RunFolder {
    /// The folder.
    pub root: PathBuf,
    /// The folder's lock (see [`FolderLock`]), released when the last clone is dropped.
    _lock: Option<Arc<FolderLock>>,
}

impl PartialEq for RunFolder {
    fn eq(&self, other: &Self) -> bool {
        self.root == other.root
    }
}

impl Eq for RunFolder {}

/// The exclusive lock of a run folder: `run.lock`, holding the writer's process id, locked with
/// `flock` (released by the kernel when the process ends, however it ends) and removed when the
/// run finishes. A second writer finds it locked and is refused; a `run.lock` that exists but
/// is not locked was left by a run that was killed (a stale lock) and is reported. (Own code
/// over a crate: the few lines of `flock` through `libc`, which the workspace already builds.)
#[derive(Debug)]
pub struct FolderLock {
    file: File,
    path: PathBuf,
    /// The text of a stale lock found when this one was taken (the killed run's), if any.
    pub stale: Option<String>,
    /// Leave the file when released (a refused attempt keeps a killed run's stale lock).
    keep_file: bool,
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Remove while still holding the lock; a waiter that opened the old file sees that its
        // file is no longer the folder's and retries (see `FolderLock::acquire`).
        if !self.keep_file {
            let _ = fs::remove_file(&self.path);
        }
        let _ = &self.file;
    }
}

#[cfg(unix)]
fn try_flock(file: &File) -> std::io::Result<bool> {
    use std::os::unix::io::AsRawFd;
    // SAFETY: flock on a file descriptor this `File` owns; no memory is passed.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Without `flock`, the lock is the file's exclusive creation: a file left by a killed run
/// cannot be told from a live one and is reported as held.
#[cfg(not(unix))]
fn try_flock(_file: &File) -> std::io::Result<bool> {
    Ok(true)
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}

impl FolderLock {
    /// Releases the lock but leaves the killed run's stale lock file as it was found (for an
    /// attempt that is refused, so that the next one still sees and reports it).
    fn keep_stale(&mut self) {
        if let Some(text) = &self.stale {
            let _ = self.file.set_len(0);
            let _ = self.file.rewind();
            let _ = self.file.write_all(text.as_bytes());
            self.keep_file = true;
        }
    }

    /// Takes the lock of folder `root` (which must exist).
    ///
    /// # Errors
    /// Another process holds it (its text, e.g. its pid, is named), or an I/O error.
    pub fn acquire(root: &Path) -> Result<Self> {
        let path = root.join(LOCK_FILE);
        for _ in 0..8 {
            #[cfg(unix)]
            let (file, created) = match OpenOptions::new()
                .read(true)
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(f) => (f, true),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    match OpenOptions::new().read(true).write(true).open(&path) {
                        Ok(f) => (f, false),
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                        Err(e) => {
                            return Err(e).with_context(|| format!("opening {}", path.display()))
                        }
                    }
                }
                Err(e) => return Err(e).with_context(|| format!("creating {}", path.display())),
            };
            #[cfg(not(unix))]
            let (file, created) = match OpenOptions::new()
                .read(true)
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(f) => (f, true),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    bail!(
                        "run folder {} is locked by another run ({} exists); if no run is writing there, delete it",
                        root.display(),
                        path.display()
                    )
                }
                Err(e) => return Err(e).with_context(|| format!("creating {}", path.display())),
            };
            let mut file = file;
            let held = try_flock(&file).with_context(|| format!("locking {}", path.display()))?;
            let mut text = String::new();
            let _ = file.read_to_string(&mut text);
            let text = text.trim().to_string();
            if !held {
                bail!(
                    "run folder {} is in use: another run ({}) is writing it; wait for it to finish or choose another --out",
                    root.display(),
                    if text.is_empty() { "pid unknown".into() } else { text }
                );
            }
            if !same_file(&file, &path) {
                // The holder finished and removed its file between our open and our lock.
                continue;
            }
            let stale = (!created).then(|| {
                if text.is_empty() {
                    "a run of unknown pid".to_string()
                } else {
                    text
                }
            });
            file.set_len(0)?;
            file.rewind()?;
            write!(file, "pid {}", std::process::id())?;
            file.sync_all()?;
            return Ok(Self {
                file,
                path,
                stale,
                keep_file: false,
            });
        }
        bail!(
            "run folder {}: could not take {} (it keeps changing); is another run starting there?",
            root.display(),
            path.display()
        )
    }
}

/// True for `PREFIX_DIGITS.EXT` (at least five digits, as [`RunFolder::frame_path`] writes
/// them: more past frame 99 999) and its `.tmp` sibling.
fn is_ours(name: &str, prefix: &str, exts: &[&str]) -> bool {
    let base = name.strip_suffix(".tmp").unwrap_or(name);
    base.strip_prefix(prefix).is_some_and(|rest| {
        exts.iter().any(|e| {
            rest.strip_suffix(e).is_some_and(|d| {
                d.len() >= 6 && d.starts_with('_') && d[1..].bytes().all(|b| b.is_ascii_digit())
            })
        })
    })
}

impl RunFolder {
    /// Creates `root` (and its parents), or reuses it when it is empty, and takes its lock
    /// ([`FolderLock`]: a folder another run is writing is refused). A non-empty folder is
    /// refused unless `force`; with `force`, the files a previous run wrote there (the
    /// [`TOP_FILES`], `frames/frame_NNNNN.{obj,ply}`, `png/frame_NNNNN.png`, and their `.tmp`
    /// leftovers) are deleted first and anything else is left alone. A stale lock (a killed
    /// run's) is named in the refusal, and reported on stderr when `force` takes it over.
    ///
    /// # Errors
    /// `root` is a file, is locked by another run, is non-empty without `force`, or cannot be
    /// created or cleaned.
    pub fn prepare(root: &Path, force: bool) -> Result<Self> {
        if root.exists() && !root.is_dir() {
            bail!(
                "run folder {} exists and is not a folder; choose another --out",
                root.display()
            );
        }
        fs::create_dir_all(root)
            .with_context(|| format!("creating run folder {}", root.display()))?;
        let mut lock = FolderLock::acquire(root)?;
        let non_empty = fs::read_dir(root)
            .with_context(|| format!("reading run folder {}", root.display()))?
            .filter_map(std::result::Result::ok)
            .any(|e| e.file_name() != LOCK_FILE);
        if non_empty && !force {
            if let Some(stale) = lock.stale.clone() {
                lock.keep_stale();
                bail!(
                    "run folder {} holds a run that was killed ({stale} left its lock); continue it with `cosserat run --resume {}`, or pass --force to overwrite it",
                    root.display(),
                    root.display()
                );
            }
            bail!(
                "run folder {} exists and is not empty; pass --force to overwrite it, or choose another --out",
                root.display()
            );
        }
        if let Some(stale) = &lock.stale {
            eprintln!(
                "warning: run folder {}: a stale lock of a killed run ({stale}) was found and taken over",
                root.display()
            );
        }
        if non_empty {
            Self::clean(root)?;
        }
        Ok(Self {
            root: root.to_path_buf(),
            _lock: Some(Arc::new(lock)),
        })
    }

    /// Opens the folder of an interrupted run to continue it: takes its lock (refused while
    /// another run writes it; a stale lock of the killed run is expected and taken over) and
    /// cleans nothing. Returns the folder and the stale lock's text, if there was one.
    ///
    /// # Errors
    /// `root` is not a folder, is locked by another run, or an I/O error.
    pub fn reopen(root: &Path) -> Result<(Self, Option<String>)> {
        if !root.is_dir() {
            bail!(
                "{} is not a run folder (no such folder); give the --out folder of the run to resume",
                root.display()
            );
        }
        let lock = FolderLock::acquire(root)?;
        let stale = lock.stale.clone();
        Ok((
            Self {
                root: root.to_path_buf(),
                _lock: Some(Arc::new(lock)),
            },
            stale,
        ))
    }

    fn clean(root: &Path) -> Result<()> {
        let remove = |p: PathBuf| -> Result<()> {
            fs::remove_file(&p).with_context(|| format!("removing old {}", p.display()))
        };
        for name in TOP_FILES {
            for n in [name.to_string(), format!("{name}.tmp")] {
                let p = root.join(n);
                if p.is_file() {
                    remove(p)?;
                }
            }
        }
        for (dir, exts) in [("frames", &[".obj", ".ply"][..]), ("png", &[".png"][..])] {
            let d = root.join(dir);
            if !d.is_dir() {
                continue;
            }
            for entry in fs::read_dir(&d).with_context(|| format!("reading {}", d.display()))? {
                let entry = entry?;
                let name = entry.file_name().to_string_lossy().into_owned();
                if entry.path().is_file() && is_ours(&name, "frame", exts) {
                    remove(entry.path())?;
                }
            }
        }
        Ok(())
    }

    /// Creates a sub-folder (`frames` or `png`).
    ///
    /// # Errors
    /// When it cannot be created.
    pub fn subdir(&self, name: &str) -> Result<PathBuf> {
        let d = self.root.join(name);
        fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
        Ok(d)
    }

    /// `frames/frame_NNNNN.EXT`.
    #[must_use]
    pub fn frame_path(&self, index: usize, ext: &str) -> PathBuf {
        self.root
            .join("frames")
            .join(format!("frame_{index:05}.{ext}"))
    }

    /// `png/frame_NNNNN.png`.
    #[must_use]
    pub fn png_path(&self, index: usize) -> PathBuf {
        self.root.join("png").join(format!("frame_{index:05}.png"))
    }

    /// `animation.gif`.
    #[must_use]
    pub fn gif_path(&self) -> PathBuf {
        self.root.join("animation.gif")
    }

    /// Writes a top-level binary file atomically.
    ///
    /// # Errors
    /// Any I/O error, naming the file.
    pub fn write_bytes(&self, name: &str, bytes: &[u8]) -> Result<PathBuf> {
        let p = self.root.join(name);
        write_atomic_bytes(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
        Ok(p)
    }

    /// Writes a top-level text file atomically.
    ///
    /// # Errors
    /// Any I/O error, naming the file.
    pub fn write_text(&self, name: &str, text: &str) -> Result<PathBuf> {
        let p = self.root.join(name);
        write_atomic_bytes(&p, text.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
        Ok(p)
    }
}

/// One row of `metrics.csv`: the state at an output frame. Energies in J, lengths in m,
/// speeds in m/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MetricsRow {
    /// Output frame index.
    pub frame: usize,
    /// Completed steps.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// ½ Σ m|v|².
    pub kinetic: f64,
    /// Stretch energy.
    pub stretch: f64,
    /// Bend energy.
    pub bend: f64,
    /// Coupling energy.
    pub coupling: f64,
    /// Gravity potential −Σ m g·r.
    pub gravity: f64,
    /// kinetic + stretch + bend + coupling + gravity.
    pub total: f64,
    /// Largest distance of a vertex from its rest position.
    pub max_displacement: f64,
    /// Largest vertex speed.
    pub max_speed: f64,
    /// The Newton solves since the previous row (implicit and static integrators; `None` for
    /// explicit runs, which then have no solver columns).
    pub solver: Option<SolverRow>,
}

/// The solver columns of a [`MetricsRow`]: the Newton solves of the steps since the previous
/// row (frame 0: none, all zero), summed, and the largest final residual among them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolverRow {
    /// Steps summed into this row.
    pub steps: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Linear iterations (1 per Newton iteration for the direct solver; CG iterations else).
    pub linear_iterations: u64,
    /// Force-sweep evaluations (line-search trials included).
    pub evaluations: u64,
    /// The largest final relative residual ‖∇G‖ / f_ref of the steps' solves.
    pub max_residual: f64,
    /// Failed steps retried as two half steps (`time.adaptive`).
    pub halvings: u64,
    /// Load increments of the static solves (1 per step when the full load converged).
    pub load_steps: u64,
}

impl SolverRow {
    /// Adds one step's solves.
    pub fn add(&mut self, s: &cosserat::sim::SolveStats) {
        self.steps += 1;
        self.newton_iterations += u64::from(s.newton_iterations);
        self.linear_iterations += u64::from(s.linear_iterations);
        self.evaluations += u64::from(s.evaluations);
        self.max_residual = self.max_residual.max(s.residual);
        self.halvings += u64::from(s.halvings);
        self.load_steps += u64::from(s.load_steps);
    }

    /// Adds another row's sums (the run's totals).
    pub fn merge(&mut self, o: &SolverRow) {
        self.steps += o.steps;
        self.newton_iterations += o.newton_iterations;
        self.linear_iterations += o.linear_iterations;
        self.evaluations += o.evaluations;
        self.max_residual = self.max_residual.max(o.max_residual);
        self.halvings += o.halvings;
        self.load_steps += o.load_steps;
    }
}

/// The solver columns of `metrics.csv` ([`SolverRow`]), after the fixed ones, in implicit and
/// static runs only.
pub const SOLVER_HEADER: &str =
    "solver_steps,newton_iterations,linear_iterations,force_evaluations,max_residual,halvings,load_steps";

/// The time series (t, f(row)) of one metric over `rows`: t in s, f's value in its unit.
pub fn history(rows: &[MetricsRow], f: impl Fn(&MetricsRow) -> f64) -> Vec<(f64, f64)> {
    rows.iter().map(|r| (r.time, f(r))).collect()
}

/// The CSV header of [`metrics_csv`].
pub const METRICS_HEADER: &str =
    "frame,step,time,kinetic,stretch,bend,coupling,gravity,total,max_displacement,max_speed";

/// `metrics.csv`: [`METRICS_HEADER`], then the [`SOLVER_HEADER`] columns when the first row
/// has [`MetricsRow::solver`] (implicit and static runs), then per probe the columns `NAME_x,NAME_y,NAME_z`
/// (`probes`, e.g. `probe_centre`: its displacement from rest in m), then one line per row,
/// numbers in shortest round-trip form ([`format_real`]: exponent notation outside
/// 1e-5 ≤ |x| < 1e16). The probe columns come last, so readers of the fixed columns are
/// unaffected. `probe_values[k][j]` is probe j's (x, y, z) in row k; a row without its probe
/// values (fewer rows of values than rows) gets empty probe fields.
#[must_use]
pub fn metrics_csv(
    rows: &[MetricsRow],
    probes: &[String],
    probe_values: &[Vec<[f64; 3]>],
) -> String {
    let mut s = String::with_capacity((64 + 60 * probes.len()) * (rows.len() + 1));
    s.push_str(METRICS_HEADER);
    let solver = rows.first().is_some_and(|r| r.solver.is_some());
    if solver {
        s.push(',');
        s.push_str(SOLVER_HEADER);
    }
    for name in probes {
        let _ = write!(s, ",{name}_x,{name}_y,{name}_z");
    }
    s.push('\n');
    for (k, r) in rows.iter().enumerate() {
        let _ = write!(
            s,
            "{},{},{}",
            r.frame,
            r.step,
            [
                r.time,
                r.kinetic,
                r.stretch,
                r.bend,
                r.coupling,
                r.gravity,
                r.total,
                r.max_displacement,
                r.max_speed
            ]
            .map(format_real)
            .join(",")
        );
        if solver {
            let v = r.solver.unwrap_or_default();
            let _ = write!(
                s,
                ",{},{},{},{},{},{},{}",
                v.steps,
                v.newton_iterations,
                v.linear_iterations,
                v.evaluations,
                format_real(v.max_residual),
                v.halvings,
                v.load_steps
            );
        }
        let values = probe_values.get(k);
        for j in 0..probes.len() {
            match values.and_then(|v| v.get(j)) {
                Some(d) => {
                    let _ = write!(s, ",{}", d.map(format_real).join(","));
                }
                None => s.push_str(",,,"),
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognizes_only_its_own_frame_files() {
        assert!(is_ours("frame_00012.ply", "frame", &[".ply"]));
        assert!(is_ours("frame_00012.ply.tmp", "frame", &[".ply"]));
        assert!(!is_ours("frame_0012.ply", "frame", &[".ply"]));
        assert!(!is_ours("frame_00012.png", "frame", &[".ply"]));
        assert!(!is_ours("notes.txt", "frame", &[".ply"]));
    }

    #[test]
    fn refuses_non_empty_folder_without_force_and_cleans_with_it() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("r");
        let f = RunFolder::prepare(&root, false).unwrap();
        f.subdir("frames").unwrap();
        f.write_text("summary.json", "{}").unwrap();
        fs::write(f.frame_path(3, "ply"), b"x").unwrap();
        fs::write(root.join("mine.txt"), b"keep").unwrap();
        drop(f);
        let e = RunFolder::prepare(&root, false).unwrap_err().to_string();
        assert!(e.contains("not empty") && e.contains("--force"), "{e}");
        RunFolder::prepare(&root, true).unwrap();
        assert!(!root.join("summary.json").exists());
        assert!(!root.join("frames/frame_00003.ply").exists());
        assert!(root.join("mine.txt").exists());
    }

    #[test]
    fn force_removes_frames_numbered_past_99999() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("r");
        let f = RunFolder::prepare(&root, false).unwrap();
        f.subdir("frames").unwrap();
        f.subdir("png").unwrap();
        for k in [99_999, 100_000, 1_234_567] {
            fs::write(f.frame_path(k, "ply"), b"x").unwrap();
            fs::write(f.png_path(k), b"x").unwrap();
        }
        drop(f);
        RunFolder::prepare(&root, true).unwrap();
        let left: Vec<_> = ["frames", "png"]
            .iter()
            .flat_map(|d| fs::read_dir(root.join(d)).unwrap())
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn a_held_lock_refuses_a_second_writer_and_a_released_one_is_reused() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("r");
        let f = RunFolder::prepare(&root, false).unwrap();
        let e = RunFolder::prepare(&root, true).unwrap_err().to_string();
        assert!(
            e.contains("in use") && e.contains(&format!("pid {}", std::process::id())),
            "{e}"
        );
        let e = RunFolder::reopen(&root).unwrap_err().to_string();
        assert!(e.contains("in use"), "{e}");
        drop(f);
        assert!(!root.join(LOCK_FILE).exists());
        // A lock file nobody holds (a killed run's) is stale: reported, and taken over.
        fs::write(root.join(LOCK_FILE), "pid 4000000").unwrap();
        let (_f, stale) = RunFolder::reopen(&root).unwrap();
        assert_eq!(stale.as_deref(), Some("pid 4000000"));
    }

    #[test]
    fn csv_has_header_and_one_line_per_row() {
        let rows = [
            MetricsRow::default(),
            MetricsRow {
                frame: 1,
                time: 0.5,
                ..MetricsRow::default()
            },
        ];
        let csv = metrics_csv(&rows, &[], &[]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], METRICS_HEADER);
        assert_eq!(lines[2], "1,0,0.5,0,0,0,0,0,0,0,0");
        let big = MetricsRow {
            kinetic: 2.5e40,
            stretch: 1.25e-7,
            ..MetricsRow::default()
        };
        assert!(metrics_csv(&[big], &[], &[]).ends_with("\n0,0,0,2.5e40,1.25e-7,0,0,0,0,0,0\n"));
        let with_probe = metrics_csv(&rows, &["probe_c".into()], &[vec![[0.5, -1.0, 0.0]]]);
        let lines: Vec<&str> = with_probe.lines().collect();
        assert_eq!(
            lines[0],
            format!("{METRICS_HEADER},probe_c_x,probe_c_y,probe_c_z")
        );
        assert_eq!(lines[1], "0,0,0,0,0,0,0,0,0,0,0,0.5,-1,0");
        assert_eq!(lines[2], "1,0,0.5,0,0,0,0,0,0,0,0,,,");
    }
}
