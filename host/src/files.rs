//! Files, one way: writing a file into place atomically, the FNV-1a hash,
//! and the little-endian binary writer and reader that the specimen file
//! (`docs/specimen-format.md`) and checkpoints share.
//!
//! Atomic: every output is written to a temporary file beside its place
//! and renamed, so a reader (a resumed sweep, a concurrent Slurm task, the
//! analysis) sees the old file or the whole new one, never half of it, and
//! a run killed while writing leaves only a stray temporary file.

use std::io;
use std::path::{Path, PathBuf};

use shatter_kernel::codec::{Codec, Sink, Source};
use shatter_kernel::math::{Quat, Vec3};

/// The temporary name beside `path` that [`write_atomic`] writes first:
/// `.NAME.tmpPID`, hidden and unique to this process, with `suffix` last
/// (an image encoder that picks its format by extension needs `.png` at
/// the end).
pub fn temporary_beside(path: &Path, suffix: &str) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp{}{suffix}", std::process::id()))
}

/// Renames the finished temporary file `tmp` to `path`, removing `tmp` if
/// that fails.
pub fn rename_into_place(tmp: &Path, path: &Path) -> io::Result<()> {
    std::fs::rename(tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(tmp);
    })
}

/// Writes `bytes` to `path` through a temporary file beside it
/// ([`temporary_beside`]) and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_via(&temporary_beside(path, ""), path, bytes)
}

/// Writes `bytes` to `tmp`, then renames it to `path`; for writers that
/// need a temporary name of their own (unique across the hosts of a
/// cluster, where process ids are not). Nothing is left at `tmp` on error.
pub fn write_via(tmp: &Path, path: &Path, bytes: &[u8]) -> io::Result<()> {
    std::fs::write(tmp, bytes).inspect_err(|_| {
        let _ = std::fs::remove_file(tmp);
    })?;
    rename_into_place(tmp, path)
}

/// The one FNV-1a 64 hash (the kernel's): file checksums, cache keys and
/// the state hash.
pub use shatter_kernel::codec::Fnv1a;

/// The 64-bit FNV-1a hash of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a::default();
    h.bytes(bytes);
    h.finish()
}

/// Builds a binary file in the kernel's encoding ([`shatter_kernel::codec`]):
/// fixed-width little-endian fields, floats as their IEEE-754 bits (so a
/// file round-trips exactly). The named methods are shorthands of [`Writer::put`].
#[derive(Clone, Debug, Default)]
pub struct Writer(Vec<u8>);

impl Sink for Writer {
    fn put(&mut self, bytes: &[u8]) {
        self.0.extend_from_slice(bytes);
    }
}

impl Writer {
    /// An empty writer with room for `n` bytes.
    pub fn with_capacity(n: usize) -> Self {
        Self(Vec::with_capacity(n))
    }
    /// Any value of the kernel's codec.
    pub fn put<T: Codec>(&mut self, v: &T) {
        v.encode(self);
    }
    /// Raw bytes.
    pub fn raw(&mut self, bytes: &[u8]) {
        self.0.extend_from_slice(bytes);
    }
    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.put(&v);
    }
    /// A `u32`.
    pub fn u32(&mut self, v: u32) {
        self.put(&v);
    }
    /// A `u64`.
    pub fn u64(&mut self, v: u64) {
        self.put(&v);
    }
    /// An `f64`.
    pub fn f64(&mut self, v: f64) {
        self.put(&v);
    }
    /// Several `f64`, in order.
    pub fn f64s(&mut self, values: &[f64]) {
        values.iter().for_each(|v| self.put(v));
    }
    /// A flag byte and the value (0 when absent).
    pub fn opt_f64(&mut self, v: Option<f64>) {
        self.put(&v);
    }
    /// x, y, z.
    pub fn vec3(&mut self, v: &Vec3) {
        self.put(v);
    }
    /// A quaternion in nalgebra's storage order (i, j, k, w).
    pub fn quat(&mut self, q: &Quat) {
        self.put(q);
    }
    /// A `u64` length and the bytes.
    pub fn blob(&mut self, bytes: &[u8]) {
        self.u64(bytes.len() as u64);
        self.raw(bytes);
    }
    /// The bytes written so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.0
    }
    /// Appends the FNV-1a 64 checksum of everything written and returns the
    /// file's bytes.
    pub fn finish_with_checksum(mut self) -> Vec<u8> {
        let sum = fnv1a64(&self.0);
        self.u64(sum);
        self.0
    }
}

/// Reads what a [`Writer`] wrote, through the kernel's [`Source`]. Every
/// read is bounds-checked; running past the end is [`Truncated`], which
/// each format turns into its own one-line message.
#[derive(Clone, Debug)]
pub struct Reader<'a> {
    src: Source<'a>,
    base: usize,
}

/// A read ran past the end of the bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Truncated;

impl<'a> Reader<'a> {
    /// A reader of `bytes` from offset `at`.
    pub fn new(bytes: &'a [u8], at: usize) -> Self {
        Self { src: Source::new(bytes.get(at..).unwrap_or_default()), base: at.min(bytes.len()) }
    }
    /// The offset of the next read.
    pub fn position(&self) -> usize {
        self.base + self.src.position()
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.src.remaining()
    }
    /// The kernel's source at the next read, to decode its structures
    /// ([`shatter_kernel::State`], [`shatter_kernel::Model`]) in place.
    pub fn source(&mut self) -> &mut Source<'a> {
        &mut self.src
    }
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], Truncated> {
        self.src.take(n).map_err(|_| Truncated)
    }
    /// Any value of the kernel's codec (of those that cannot be malformed,
    /// only truncated).
    pub fn get<T: Codec>(&mut self) -> Result<T, Truncated> {
        T::decode(&mut self.src).map_err(|_| Truncated)
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8, Truncated> {
        self.get()
    }
    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, Truncated> {
        self.get()
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, Truncated> {
        self.get()
    }
    /// An `f64`.
    pub fn f64(&mut self) -> Result<f64, Truncated> {
        self.get()
    }
    /// A flag byte and a value: the value when the flag is not 0.
    pub fn opt_f64(&mut self) -> Result<Option<f64>, Truncated> {
        self.get()
    }
    /// x, y, z.
    pub fn vec3(&mut self) -> Result<Vec3, Truncated> {
        self.get()
    }
    /// A quaternion in nalgebra's storage order (i, j, k, w).
    pub fn quat(&mut self) -> Result<Quat, Truncated> {
        self.get()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_vectors() {
        // From the FNV reference (Fowler, Noll, Vo): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        let mut h = Fnv1a::default();
        h.bytes(b"fo");
        h.bytes(b"obar");
        assert_eq!(h.finish(), fnv1a64(b"foobar"));
    }

    #[test]
    fn writer_and_reader_round_trip() {
        let mut w = Writer::default();
        w.u8(7);
        w.u32(0xdead_beef);
        w.opt_f64(Some(-0.0));
        w.opt_f64(None);
        w.vec3(&Vec3::new(1.0, f64::MIN_POSITIVE, -3.5));
        w.quat(&Quat::new(0.5, -0.5, 0.5, -0.5));
        w.blob(b"json");
        let bytes = w.finish_with_checksum();
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        assert_eq!(fnv1a64(body).to_le_bytes(), sum);
        let mut r = Reader::new(body, 0);
        assert_eq!(r.u8(), Ok(7));
        assert_eq!(r.u32(), Ok(0xdead_beef));
        assert_eq!(r.opt_f64().map(|v| v.map(f64::to_bits)), Ok(Some((-0.0f64).to_bits())));
        assert_eq!(r.opt_f64(), Ok(None));
        assert_eq!(r.vec3(), Ok(Vec3::new(1.0, f64::MIN_POSITIVE, -3.5)));
        assert_eq!(r.quat(), Ok(Quat::new(0.5, -0.5, 0.5, -0.5)));
        let n = r.u64().expect("length") as usize;
        assert_eq!(r.take(n), Ok(&b"json"[..]));
        assert_eq!(r.remaining(), 0);
        assert_eq!(r.u8(), Err(Truncated));
        assert_eq!(Reader::new(b"abc", 1).take(usize::MAX), Err(Truncated));
    }

    #[test]
    fn write_atomic_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("shatter-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("folder");
        let path = dir.join("out.json");
        write_atomic(&path, b"one").expect("write");
        write_atomic(&path, b"two").expect("overwrite");
        assert_eq!(std::fs::read(&path).expect("read"), b"two");
        let names: Vec<_> = std::fs::read_dir(&dir).expect("list").map(|e| e.expect("entry").file_name()).collect();
        assert_eq!(names, ["out.json"]);
        let err = write_atomic(&dir.join("missing").join("x"), b"").expect_err("no such folder");
        assert_eq!(err.kind(), io::ErrorKind::NotFound);
        std::fs::remove_dir_all(&dir).expect("clean up");
    }
}
