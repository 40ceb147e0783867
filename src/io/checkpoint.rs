//! Checkpoints: the whole state of a run, bit for bit, in one file.
//!
//! Layout (little endian): the magic `SPHCKPT1`, the dimension (u32), the
//! scene's TOML text, the run's bookkeeping (time, step, dt, next frame), every
//! per-particle array at full precision, and an FNV-1a checksum of all of it.
//! Files are written atomically (temporary file, then rename), so a crash never
//! leaves a half-written checkpoint in place of the last good one.

use super::atomic::write_file;
use std::path::Path;
use thiserror::Error;

const MAGIC: &[u8; 8] = b"SPHCKPT1";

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
    /// Whether the rate arrays hold the rates of this state.
    pub rates_current: bool,
    /// The next frame number.
    pub next_frame: u64,
    /// Ids of removed particles.
    pub removed: Vec<u64>,
    /// Per particle: id.
    pub id: Vec<u64>,
    /// Per particle: whether it is a wall.
    pub wall: Vec<bool>,
    /// Per particle, `dimension` values each: position, velocity, acceleration,
    /// XSPH correction, concentration gradient, wall velocity.
    pub vectors: [Vec<f64>; 6],
    /// Per particle: mass, density, pressure, density rate.
    pub scalars: [Vec<f64>; 4],
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
    fn u64s(&mut self, v: &[u64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.u64(*x);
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
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().map_err(|_| "short")?))
    }
    fn len(&mut self, each: usize) -> Result<usize, String> {
        let n = self.u64()? as usize;
        if n.checked_mul(each).is_none_or(|b| b > self.bytes.len() - self.at) {
            return Err(format!("an array of {n} entries does not fit in the file"));
        }
        Ok(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        Ok(self.take(8 * n)?.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect())
    }
    fn u64s(&mut self) -> Result<Vec<u64>, String> {
        let n = self.len(8)?;
        Ok(self.take(8 * n)?.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect())
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

impl RunState {
    /// The checkpoint's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer(MAGIC.to_vec());
        w.u64(self.dimension as u64);
        w.u64(self.scene.len() as u64);
        w.0.extend_from_slice(self.scene.as_bytes());
        w.f64s(&[self.time, self.dt]);
        w.u64s(&[self.step, self.rates_current as u64, self.next_frame]);
        w.u64s(&self.removed);
        w.u64s(&self.id);
        w.u64s(&self.wall.iter().map(|&b| b as u64).collect::<Vec<_>>());
        for v in &self.vectors {
            w.f64s(v);
        }
        for s in &self.scalars {
            w.f64s(s);
        }
        let sum = fnv1a(&w.0);
        w.u64(sum);
        w.0
    }

    /// Parses a checkpoint's bytes; `path` names it in messages.
    pub fn from_bytes(bytes: &[u8], path: &str) -> Result<Self, CheckpointError> {
        let invalid = |message: String| CheckpointError::Invalid { path: path.to_string(), message };
        if bytes.len() < 16 || &bytes[..8] != MAGIC {
            return Err(invalid("it does not start with SPHCKPT1".into()));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body) != u64::from_le_bytes(tail.try_into().unwrap_or([0; 8])) {
            return Err(invalid("the checksum does not match (truncated or corrupted)".into()));
        }
        let mut r = Reader { bytes: body, at: 8 };
        let parse = |r: &mut Reader| -> Result<Self, String> {
            let dimension = r.u64()? as usize;
            if !(1..=3).contains(&dimension) {
                return Err(format!("dimension {dimension}"));
            }
            let n = r.len(1)?;
            let scene = String::from_utf8(r.take(n)?.to_vec()).map_err(|_| "the scene is not UTF-8")?;
            let times = r.f64s()?;
            let counts = r.u64s()?;
            let (&[time, dt], &[step, rates, next_frame]) = (&times[..], &counts[..]) else {
                return Err("bad header".into());
            };
            let removed = r.u64s()?;
            let id = r.u64s()?;
            let wall = r.u64s()?.into_iter().map(|b| b != 0).collect::<Vec<_>>();
            let vectors = [r.f64s()?, r.f64s()?, r.f64s()?, r.f64s()?, r.f64s()?, r.f64s()?];
            let scalars = [r.f64s()?, r.f64s()?, r.f64s()?, r.f64s()?];
            let np = id.len();
            if wall.len() != np
                || vectors.iter().any(|v| v.len() != np * dimension)
                || scalars.iter().any(|s| s.len() != np)
            {
                return Err("the arrays disagree in length".into());
            }
            Ok(Self {
                dimension,
                scene,
                time,
                step,
                dt,
                rates_current: rates != 0,
                next_frame,
                removed,
                id,
                wall,
                vectors,
                scalars,
            })
        };
        parse(&mut r).map_err(invalid)
    }

    /// Writes the checkpoint to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        write_file(path, self.to_bytes())
            .map_err(|error| CheckpointError::Io { path: path.display().to_string(), error })
    }

    /// Reads a checkpoint.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|error| CheckpointError::Io { path: name.clone(), error })?;
        Self::from_bytes(&bytes, &name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> RunState {
        RunState {
            dimension: 2,
            scene: "dimension = 2\n".into(),
            time: 0.125,
            step: 7,
            dt: 1e-4,
            rates_current: true,
            next_frame: 3,
            removed: vec![4],
            id: vec![0, 1],
            wall: vec![false, true],
            vectors: std::array::from_fn(|k| vec![k as f64, 0.1, f64::MIN_POSITIVE, -0.0]),
            scalars: std::array::from_fn(|k| vec![k as f64 + 1.0 / 3.0, 2.0]),
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let s = sample();
        let back = RunState::from_bytes(&s.to_bytes(), "x").unwrap();
        assert_eq!(back, s);
        assert_eq!(back.vectors[0][3].to_bits(), (-0.0f64).to_bits());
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
            RunState::from_bytes(b"hello world, not a checkpoint", "c").unwrap_err().to_string().contains("SPHCKPT1")
        );
    }
}
