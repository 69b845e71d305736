//! Response bodies that the kernel sends without a copy: bytes kept in an in-memory file (a
//! sealed `memfd`) and mapped read-only, so that the connection's writer
//! ([`crate::conn`]'s `ProblemIo`) hands them to the socket with `sendfile(2)`, as nginx sends a
//! static file, instead of copying them into the socket's buffer with `writev(2)`.
//!
//! A cached picture is tens of kilobytes; copying it into the socket was the largest single cost
//! of a cached `GET /v1/render.png` (BENCHMARKS.md §7). [`bytes`] gives a [`Bytes`] whose memory
//! is such a mapping; every clone and slice of it points into the mapping, and [`find`] tells the
//! writer, from a buffer's address alone, which file and offset hold it. hyper, the routes and
//! the caches see ordinary `Bytes`.
//!
//! The file is sealed against writes before it is mapped, so the pages the kernel sends are
//! the bytes given, for as long as any socket holds them (the kernel keeps its own reference to
//! a page it sends; closing the file and unmapping it does not change what was sent).
//! At most [`MAX_FILES`] exist at once (each holds a file descriptor); beyond, and on other
//! systems than Linux, [`bytes`] answers `None` and the body is sent as before.

use bytes::Bytes;

/// Most memory files at once.
pub const MAX_FILES: usize = 256;

/// Bodies smaller than this are copied as before: a sendfile call costs more than copying them.
pub const MIN_BYTES: usize = 16 << 10;

/// `data` in a sealed memory file, mapped; `None` when it is smaller than [`MIN_BYTES`], when
/// [`MAX_FILES`] exist already, or when the system refuses.
pub fn bytes(data: &[u8]) -> Option<Bytes> {
    if data.len() < MIN_BYTES {
        return None;
    }
    imp::bytes(data)
}

/// Where the bytes at `ptr` (the start of a buffer `len` long) are kept: the file descriptor,
/// their offset in it, and how many of the `len` bytes it holds from there; `None` for memory
/// that is not a memory file's.
pub(crate) fn find(ptr: *const u8, len: usize) -> Option<(i32, u64, usize)> {
    imp::find(ptr, len)
}

#[cfg(target_os = "linux")]
mod imp {
    use std::collections::BTreeMap;
    use std::io::Write;
    use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
    use std::sync::RwLock;
    use std::sync::atomic::{AtomicUsize, Ordering};

    use bytes::Bytes;

    /// The mapped files, by the address of their first byte: (address past the last byte, fd).
    static FILES: RwLock<BTreeMap<usize, (usize, i32)>> = RwLock::new(BTreeMap::new());
    /// How many are mapped (read without the lock: most buffers are not in one).
    static COUNT: AtomicUsize = AtomicUsize::new(0);

    /// One mapped, sealed memory file; unmapped and closed when the last `Bytes` of it goes.
    struct Mapped {
        ptr: *const u8,
        len: usize,
        /// Used through [`FILES`] (by its number); closed with the mapping.
        _fd: OwnedFd,
    }

    // The mapping is read-only and lives until `drop`: it may be read from any thread.
    unsafe impl Send for Mapped {}
    unsafe impl Sync for Mapped {}

    impl AsRef<[u8]> for Mapped {
        fn as_ref(&self) -> &[u8] {
            // SAFETY: `ptr` is a live read-only mapping of `len` bytes until `drop`.
            unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
        }
    }

    impl Drop for Mapped {
        fn drop(&mut self) {
            FILES
                .write()
                .unwrap_or_else(|e| e.into_inner())
                .remove(&(self.ptr as usize));
            COUNT.fetch_sub(1, Ordering::Relaxed);
            // SAFETY: the mapping is ours, and no `Bytes` of it is left.
            unsafe { libc::munmap(self.ptr as *mut libc::c_void, self.len) };
        }
    }

    pub(super) fn bytes(data: &[u8]) -> Option<Bytes> {
        if COUNT.fetch_add(1, Ordering::Relaxed) >= super::MAX_FILES {
            COUNT.fetch_sub(1, Ordering::Relaxed);
            return None;
        }
        let made = map(data);
        if made.is_none() {
            COUNT.fetch_sub(1, Ordering::Relaxed);
        }
        made
    }

    fn map(data: &[u8]) -> Option<Bytes> {
        // SAFETY: a plain system call on a constant name.
        let raw = unsafe {
            libc::memfd_create(
                c"glory-body".as_ptr(),
                libc::MFD_CLOEXEC | libc::MFD_ALLOW_SEALING,
            )
        };
        if raw < 0 {
            return None;
        }
        // SAFETY: `raw` is a new descriptor that nothing else owns.
        let fd = unsafe { OwnedFd::from_raw_fd(raw) };
        let mut file = std::fs::File::from(fd);
        file.write_all(data).ok()?;
        let fd = OwnedFd::from(file);
        let seals =
            libc::F_SEAL_WRITE | libc::F_SEAL_GROW | libc::F_SEAL_SHRINK | libc::F_SEAL_SEAL;
        // SAFETY: fcntl on a descriptor we own.
        if unsafe { libc::fcntl(fd.as_raw_fd(), libc::F_ADD_SEALS, seals) } != 0 {
            return None;
        }
        // SAFETY: maps `data.len()` bytes of our file read-only; checked for failure below.
        let ptr = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                data.len(),
                libc::PROT_READ,
                libc::MAP_SHARED,
                fd.as_raw_fd(),
                0,
            )
        };
        if ptr == libc::MAP_FAILED {
            return None;
        }
        let start = ptr as usize;
        FILES
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .insert(start, (start + data.len(), fd.as_raw_fd()));
        Some(Bytes::from_owner(Mapped {
            ptr: ptr as *const u8,
            len: data.len(),
            _fd: fd,
        }))
    }

    pub(super) fn find(ptr: *const u8, len: usize) -> Option<(i32, u64, usize)> {
        if COUNT.load(Ordering::Relaxed) == 0 || len == 0 {
            return None;
        }
        let at = ptr as usize;
        let files = FILES.read().unwrap_or_else(|e| e.into_inner());
        let (&start, &(end, fd)) = files.range(..=at).next_back()?;
        (at < end).then(|| (fd, (at - start) as u64, len.min(end - at)))
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    use bytes::Bytes;

    pub(super) fn bytes(_: &[u8]) -> Option<Bytes> {
        None
    }

    pub(super) fn find(_: *const u8, _: usize) -> Option<(i32, u64, usize)> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_memory_file_holds_the_bytes_and_is_found_by_address() {
        let data: Vec<u8> = (0..100_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let made = bytes(&data);
        if !cfg!(target_os = "linux") {
            assert!(made.is_none());
            return;
        }
        let b = made.expect("Linux makes memory files");
        assert_eq!(&b[..], &data[..]);
        let tail = b.slice(40_000..);
        let (fd, offset, n) = find(tail.as_ptr(), tail.len() + 10).unwrap();
        assert!(fd >= 0);
        assert_eq!((offset, n), (40_000, 60_000));
        assert!(find(data.as_ptr(), data.len()).is_none());
        assert!(bytes(&data[..100]).is_none(), "small bodies are copied");
        let at = b.as_ptr();
        drop((b, tail));
        assert!(find(at, 1).is_none(), "forgotten once the last Bytes goes");
    }
}
