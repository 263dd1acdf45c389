//! Writing outputs safely: never over an input, never half-written (temp file in the same folder, then rename).

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// Fails if `out` is one of `inputs` (the same file by path, after resolving links).
pub fn refuse_overwriting_input(out: &Path, inputs: &[&Path]) -> Result<()> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    if let Some(o) = canon(out) {
        for i in inputs {
            if canon(i).as_ref() == Some(&o) {
                bail!(
                    "output {} is the input file; choose another output path",
                    out.display()
                );
            }
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Streams what `write` writes to `path` atomically: into a temporary file beside it (buffered), renamed over
/// `path` only when everything was written, removed otherwise.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!("output folder {} does not exist", dir.display());
    }
    let name = path
        .file_name()
        .with_context(|| format!("output path {} has no file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = std::fs::File::create(&tmp)
        .and_then(|f| {
            std::thread::scope(|scope| {
                let mut w = BackgroundWriter::new(scope, f);
                write(&mut w)?;
                w.finish()
            })
        })
        .and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    Ok(())
}

/// Bytes of a chunk handed to the writer thread.
const CHUNK: usize = 256 << 10;
/// Bytes of the buffer before the thread starts, as `BufWriter`'s.
const SMALL_CHUNK: usize = 64 << 10;
/// Bytes written on the caller's thread before the writer thread is started: a 129² mesh (0.6 MB) was 6 % slower to
/// write with the thread than without, a 257² one (2.5 MB) 11 % faster.
const BYTES_BEFORE_THREAD: usize = 1 << 20;

/// A buffered writer whose full buffers are written by a second thread, so that the kernel's copy of one chunk into
/// the page cache overlaps the formatting of the next (a 257² mesh is 2.5 MB of PLY). The first megabyte is written
/// on the caller's thread, so a small output starts no thread, and so is everything when no thread can be had.
/// Chunks are written in order by the one thread; its first error ends the stream and is what `finish` returns.
struct BackgroundWriter<'scope, 'env> {
    scope: &'scope std::thread::Scope<'scope, 'env>,
    buf: Vec<u8>,
    file: std::fs::File,
    /// Bytes written so far on this thread; `None` once the writer thread was tried (started or not).
    written_here: Option<usize>,
    thread: Option<WriterThread<'scope>>,
}

/// The writer thread: chunks go to it in order and come back, written, to be filled again.
struct WriterThread<'scope> {
    chunks: std::sync::mpsc::SyncSender<Vec<u8>>,
    spare: std::sync::mpsc::Receiver<Vec<u8>>,
    handle: std::thread::ScopedJoinHandle<'scope, std::io::Result<()>>,
}

impl<'scope, 'env> BackgroundWriter<'scope, 'env> {
    fn new(scope: &'scope std::thread::Scope<'scope, 'env>, file: std::fs::File) -> Self {
        BackgroundWriter {
            scope,
            buf: Vec::with_capacity(SMALL_CHUNK),
            file,
            written_here: Some(0),
            thread: None,
        }
    }

    /// Starts the writer thread on a second handle of the file; `None` when none can be had.
    fn start(&self) -> Option<WriterThread<'scope>> {
        use std::io::Write;
        let mut file = self.file.try_clone().ok()?;
        let (chunks, to_write) = std::sync::mpsc::sync_channel::<Vec<u8>>(1);
        let (back, spare) = std::sync::mpsc::channel();
        let handle = std::thread::Builder::new()
            .name("gimcodec-write".into())
            .spawn_scoped(self.scope, move || {
                for chunk in to_write {
                    file.write_all(&chunk)?;
                    // The caller may have stopped taking chunks back; this one is then simply dropped.
                    let _ = back.send(chunk);
                }
                Ok(())
            })
            .ok()?;
        Some(WriterThread {
            chunks,
            spare,
            handle,
        })
    }

    /// Writes the full buffer, through the writer thread where there is one, and leaves an empty buffer.
    fn hand_over(&mut self) -> std::io::Result<()> {
        use std::io::Write;
        let Some(t) = &self.thread else {
            self.file.write_all(&self.buf)?;
            let len = self.buf.len();
            self.buf.clear();
            if let Some(n) = self.written_here.as_mut() {
                *n += len;
                if *n >= BYTES_BEFORE_THREAD {
                    self.written_here = None;
                    self.thread = self.start();
                    if self.thread.is_some() {
                        self.buf.reserve_exact(CHUNK);
                    }
                }
            }
            return Ok(());
        };
        let mut next = t
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(CHUNK));
        next.clear();
        let full = std::mem::replace(&mut self.buf, next);
        self.send(full)
    }

    /// Gives `chunk` to the writer thread; if it stopped, its error.
    fn send(&mut self, chunk: Vec<u8>) -> std::io::Result<()> {
        let sent = self.thread.as_ref().map(|t| t.chunks.send(chunk));
        if matches!(sent, Some(Err(_))) {
            return Err(self
                .join()
                .err()
                .unwrap_or_else(|| std::io::Error::other("the writer thread stopped")));
        }
        Ok(())
    }

    /// Waits for the writer thread, if there is one, and returns its error.
    fn join(&mut self) -> std::io::Result<()> {
        let Some(WriterThread { chunks, handle, .. }) = self.thread.take() else {
            return Ok(());
        };
        // Dropping the sender ends the thread's loop; it must go before the wait.
        drop(chunks);
        handle
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    }

    /// Writes what is buffered and waits until every byte is in the file.
    fn finish(mut self) -> std::io::Result<()> {
        use std::io::Write;
        if self.thread.is_none() {
            return self.file.write_all(&self.buf);
        }
        let last = std::mem::take(&mut self.buf);
        if !last.is_empty() {
            self.send(last)?;
        }
        self.join()
    }

    /// The buffer's size: small until the writer thread takes chunks.
    fn chunk(&self) -> usize {
        if self.thread.is_some() {
            CHUNK
        } else {
            SMALL_CHUNK
        }
    }
}

impl std::io::Write for BackgroundWriter<'_, '_> {
    fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
        let size = self.chunk();
        let n = data.len().min(size - self.buf.len());
        self.buf.extend_from_slice(&data[..n]);
        if self.buf.len() == size {
            self.hand_over()?;
        }
        Ok(n)
    }

    /// The bytes go to the file when a chunk fills or at `finish`: nothing to do here.
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Lower-case extension of a path, or an error that says which extensions are accepted.
pub fn extension(path: &Path, accepted: &[&str]) -> Result<String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if accepted.contains(&ext.as_str()) {
        Ok(ext)
    } else {
        bail!(
            "{}: unsupported extension; use one of {}",
            path.display(),
            accepted
                .iter()
                .map(|e| format!(".{e}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

pub fn read_input(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Writes one line to stdout; a closed pipe ends the program with success, as it does for other Unix tools.
pub fn stdout_line(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{args}") {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("gimcodec: error: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outputs below, at and far above the size at which the writer thread starts come out byte for byte, written
    /// in pieces of uneven sizes, and no temporary file is left.
    #[test]
    fn atomic_writes_keep_every_byte_with_and_without_the_writer_thread() {
        let dir = std::env::temp_dir().join(format!("gimcodec-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for len in [
            0,
            1,
            SMALL_CHUNK,
            BYTES_BEFORE_THREAD,
            3 * CHUNK + 12_345 + BYTES_BEFORE_THREAD,
        ] {
            let data: Vec<u8> = (0..len).map(|k| (k * 31 % 251) as u8).collect();
            let path = dir.join(format!("out-{len}.bin"));
            write_atomic_with(&path, |w| {
                let mut at = 0;
                for piece in [1usize, 7, 4096, 100_000, 13].iter().cycle() {
                    if at == data.len() {
                        break;
                    }
                    let end = (at + piece).min(data.len());
                    w.write_all(&data[at..end])?;
                    at = end;
                }
                Ok(())
            })
            .unwrap();
            assert!(std::fs::read(&path).unwrap() == data, "{len} bytes differ");
        }
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(left.is_empty(), "temporary files left: {left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
