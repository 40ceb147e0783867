//! Checkpoints: the whole state of a run, bit for bit, in one file.
//!
//! Layout (little endian): the magic `SPHCKPT2`, the dimension (u64), the
//! scene's TOML text, the run's bookkeeping (time, dt, end time; step, rates
//! flag, next frame), the ids of removed particles, the particles' ids and
//! wall flags, then every per-particle field by name (name, then its values at
//! full precision, components interleaved), and an FNV-1a checksum of all of
//! it. Fields are named, so a solver adds its own without changing the layout.
//! Files are written atomically and flushed to the disk (see
//! [`super::atomic::write_file`]), so a crash never leaves a
//! half-written or empty checkpoint in place of the last good one.
//!
//! The reader never panics: a file that is short, corrupted, or whose lengths
//! do not add up is refused with what is wrong.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

use super::atomic::write_file;
use std::path::Path;
use thiserror::Error;

const MAGIC: &[u8; 8] = b"SPHCKPT2";

/// A checkpoint that cannot be read.
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// The file cannot be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        error: std::io::Error,
    },
    /// A state that is not written (a non-finite value).
    #[error("{path}: not written: {message}")]
    NotWritten {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The content is not a valid checkpoint.
    #[error("{path}: not a valid checkpoint: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// The state of a run, independent of the dimension.
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    /// The dimension.
    pub dimension: usize,
    /// The scene's TOML text.
    pub scene: String,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The last step (s).
    pub dt: f64,
    /// The time the run was asked to reach (s).
    pub end_time: f64,
    /// Whether the rate fields hold the rates of this state.
    pub rates_current: bool,
    /// The next frame number.
    pub next_frame: u64,
    /// Ids of removed particles.
    pub removed: Vec<u64>,
    /// Per particle: id.
    pub id: Vec<u64>,
    /// Per particle: whether it is a wall.
    pub wall: Vec<bool>,
    /// Per-particle fields by name, each with `components` values per
    /// particle, interleaved; in the order the simulation lists them.
    pub fields: Vec<(String, Vec<f64>)>,
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
    fn u64s(&mut self, v: impl ExactSizeIterator<Item = u64>) {
        self.u64(v.len() as u64);
        for x in v {
            self.u64(x);
        }
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len()).ok_or("the file ends early")?;
        let s = self.bytes.get(self.at..end).ok_or("the file ends early")?;
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, String> {
        let b: [u8; 8] = self.take(8)?.try_into().map_err(|_| "the file ends early")?;
        Ok(u64::from_le_bytes(b))
    }
    fn len(&mut self, each: usize) -> Result<usize, String> {
        let n = usize::try_from(self.u64()?).map_err(|_| "an array length does not fit this machine")?;
        let left = self.bytes.len().saturating_sub(self.at);
        if n.checked_mul(each).is_none_or(|b| b > left) {
            return Err(format!("an array of {n} entries does not fit in the file"));
        }
        Ok(n)
    }
    fn bytes(&mut self) -> Result<&[u8], String> {
        let n = self.len(1)?;
        self.take(n)
    }
    fn words(&mut self) -> Result<impl Iterator<Item = [u8; 8]> + '_, String> {
        let n = self.len(8)?;
        Ok(self.take(8 * n)?.chunks_exact(8).map(|c| {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            w
        }))
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        Ok(self.words()?.map(f64::from_le_bytes).collect())
    }
    fn u64s(&mut self) -> Result<Vec<u64>, String> {
        Ok(self.words()?.map(u64::from_le_bytes).collect())
    }
}

/// The most steps a checkpoint may count, and the largest particle id: 2⁵³,
/// below which every count is exact as a double.
pub const MAX_COUNT: u64 = 1 << 53;

/// Refuses bookkeeping no run writes: times that are not finite or negative,
/// counts and ids beyond [`MAX_COUNT`], a frame number beyond the most frames
/// a run writes, an id twice.
fn bookkeeping(
    time: f64,
    dt: f64,
    end_time: f64,
    step: u64,
    next_frame: u64,
    id: &[u64],
    removed: &[u64],
) -> Result<(), String> {
    for (what, v) in [("time", time), ("time step", dt)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("its {what} is {v}, expected a finite number ≥ 0"));
        }
    }
    if !(end_time.is_finite() && end_time > 0.0) {
        return Err(format!("its end time is {end_time}, expected a finite number > 0"));
    }
    if step > MAX_COUNT {
        return Err(format!("its step count {step} is beyond {MAX_COUNT}"));
    }
    let max_frame = crate::limits::MAX_FRAMES as u64 + 1;
    if next_frame > max_frame {
        return Err(format!("its next frame number {next_frame} is beyond the {max_frame} frames a run writes"));
    }
    if let Some(big) = id.iter().chain(removed).find(|&&i| i > MAX_COUNT) {
        return Err(format!("a particle id {big} is beyond {MAX_COUNT}"));
    }
    let mut all: Vec<u64> = id.iter().chain(removed).copied().collect();
    all.sort_unstable();
    if let Some(w) = all.windows(2).find(|w| w.first() == w.get(1)) {
        return Err(format!("the particle id {} appears twice", w.first().copied().unwrap_or_default()));
    }
    Ok(())
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

impl RunState {
    /// The field `name`, if the state has it.
    pub fn field(&self, name: &str) -> Option<&[f64]> {
        self.fields.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }

    /// The checkpoint's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer(MAGIC.to_vec());
        w.u64(self.dimension as u64);
        w.bytes(self.scene.as_bytes());
        w.f64s(&[self.time, self.dt, self.end_time]);
        w.u64s([self.step, self.rates_current as u64, self.next_frame].into_iter());
        w.u64s(self.removed.iter().copied());
        w.u64s(self.id.iter().copied());
        w.u64s(self.wall.iter().map(|&b| b as u64));
        w.u64(self.fields.len() as u64);
        for (name, values) in &self.fields {
            w.bytes(name.as_bytes());
            w.f64s(values);
        }
        let sum = fnv1a(&w.0);
        w.u64(sum);
        w.0
    }

    /// Parses a checkpoint's bytes; `path` names it in messages.
    pub fn from_bytes(bytes: &[u8], path: &str) -> Result<Self, CheckpointError> {
        let invalid = |message: String| CheckpointError::Invalid { path: path.to_string(), message };
        match bytes.get(..8) {
            Some(m) if m == MAGIC => {}
            Some(m) if m == b"SPHCKPT1" => {
                return Err(invalid(
                    "it was written by an earlier version of sph (SPHCKPT1), whose checkpoints this version cannot continue"
                        .into(),
                ));
            }
            _ => return Err(invalid("it does not start with SPHCKPT2".into())),
        }
        let split =
            bytes.len().checked_sub(8).filter(|&s| s >= 8).ok_or_else(|| invalid("the file ends early".into()))?;
        let (body, tail) = bytes.split_at(split);
        let mut sum = [0u8; 8];
        sum.copy_from_slice(tail);
        if fnv1a(body) != u64::from_le_bytes(sum) {
            return Err(invalid("the checksum does not match (truncated or corrupted)".into()));
        }
        let mut r = Reader { bytes: body, at: 8 };
        let parse = |r: &mut Reader| -> Result<Self, String> {
            let dimension = r.u64()?;
            if !(1..=3).contains(&dimension) {
                return Err(format!("dimension {dimension}, expected 1, 2 or 3"));
            }
            let dimension = dimension as usize;
            let scene = String::from_utf8(r.bytes()?.to_vec()).map_err(|_| "the scene is not UTF-8")?;
            let times = r.f64s()?;
            let counts = r.u64s()?;
            let (&[time, dt, end_time], &[step, rates, next_frame]) = (&times[..], &counts[..]) else {
                return Err("bad header".into());
            };
            let removed = r.u64s()?;
            let id = r.u64s()?;
            let wall = r.u64s()?.into_iter().map(|b| b != 0).collect::<Vec<_>>();
            let count = r.u64()?;
            let mut fields = Vec::new();
            for _ in 0..count {
                let name = String::from_utf8(r.bytes()?.to_vec()).map_err(|_| "a field name is not UTF-8")?;
                let values = r.f64s()?;
                fields.push((name, values));
            }
            let np = id.len();
            if wall.len() != np {
                return Err(format!("{} wall flags for {np} particles", wall.len()));
            }
            for (name, values) in &fields {
                if values.len() % np.max(1) != 0 || (np == 0 && !values.is_empty()) {
                    return Err(format!("field `{name}` has {} values for {np} particles", values.len()));
                }
            }
            if r.at != r.bytes.len() {
                return Err(format!("{} bytes follow the last field", r.bytes.len() - r.at));
            }
            bookkeeping(time, dt, end_time, step, next_frame, &id, &removed)?;
            Ok(Self {
                dimension,
                scene,
                time,
                step,
                dt,
                end_time,
                rates_current: rates != 0,
                next_frame,
                removed,
                id,
                wall,
                fields,
            })
        };
        parse(&mut r).map_err(invalid)
    }

    /// Writes the checkpoint to `path` atomically and durably.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let refuse = |message: String| CheckpointError::NotWritten { path: path.display().to_string(), message };
        for (what, v) in [("time", self.time), ("time step", self.dt), ("end time", self.end_time)] {
            if !v.is_finite() {
                return Err(refuse(format!("its {what} is {v}; sph writes finite values only")));
            }
        }
        for (name, values) in &self.fields {
            let components = values.len() / self.id.len().max(1);
            super::finite_values(name, values, components).map_err(|e| refuse(e.to_string()))?;
        }
        write_file(path, self.to_bytes())
            .map_err(|error| CheckpointError::Io { path: path.display().to_string(), error })
    }

    /// Reads a checkpoint.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let name = path.display().to_string();
        let bytes = super::input::read_bytes(path, "the checkpoint", super::input::DATA_LIMIT)
            .map_err(|e| CheckpointError::Io { path: name.clone(), error: e.into_io() })?;
        Self::from_bytes(&bytes, &name)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    pub(crate) fn sample() -> RunState {
        RunState {
            dimension: 2,
            scene: "dimension = 2\n".into(),
            time: 0.125,
            step: 7,
            dt: 1e-4,
            end_time: 1.0,
            rates_current: true,
            next_frame: 3,
            removed: vec![4],
            id: vec![0, 1],
            wall: vec![false, true],
            fields: vec![
                ("position".into(), vec![0.0, 0.1, f64::MIN_POSITIVE, -0.0]),
                ("mass".into(), vec![1.0 / 3.0, 2.0]),
            ],
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let s = sample();
        let back = RunState::from_bytes(&s.to_bytes(), "x").unwrap();
        assert_eq!(back, s);
        assert_eq!(back.field("position").unwrap()[3].to_bits(), (-0.0f64).to_bits());
        assert_eq!(back.field("nothing"), None);
    }

    #[test]
    fn damaged_files_are_refused() {
        let bytes = sample().to_bytes();
        let err = RunState::from_bytes(&bytes[..bytes.len() - 3], "c.bin").unwrap_err().to_string();
        assert!(err.contains("c.bin") && err.contains("checksum"), "{err}");
        let mut flipped = bytes.clone();
        flipped[40] ^= 1;
        assert!(RunState::from_bytes(&flipped, "c").unwrap_err().to_string().contains("checksum"));
        assert!(
            RunState::from_bytes(b"hello world, not a checkpoint", "c").unwrap_err().to_string().contains("SPHCKPT2")
        );
        assert!(RunState::from_bytes(b"SPHCKPT2", "c").unwrap_err().to_string().contains("ends early"));
        let mut old = bytes.clone();
        old[..8].copy_from_slice(b"SPHCKPT1");
        assert!(RunState::from_bytes(&old, "c").unwrap_err().to_string().contains("earlier version"));
    }

    /// A body whose checksum is right but whose lengths lie is refused, not
    /// allocated or indexed past its end.
    #[test]
    fn lying_lengths_are_refused() {
        let mut s = sample();
        s.fields[1].1.push(5.0); // three masses for two particles
        let err = RunState::from_bytes(&s.to_bytes(), "c").unwrap_err().to_string();
        assert!(err.contains("`mass` has 3 values for 2 particles"), "{err}");
        let mut s = sample();
        s.wall.pop();
        assert!(RunState::from_bytes(&s.to_bytes(), "c").unwrap_err().to_string().contains("wall flags"));
        // A length field claiming more than the file holds, with a fresh checksum.
        let mut bytes = sample().to_bytes();
        bytes.truncate(bytes.len() - 8);
        bytes[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
        let sum = fnv1a(&bytes);
        bytes.extend_from_slice(&sum.to_le_bytes());
        let err = RunState::from_bytes(&bytes, "c").unwrap_err().to_string();
        assert!(err.contains("does not fit"), "{err}");
    }
}
