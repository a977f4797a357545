//! The system calls the record folder needs and std has no form for:
//! everything relative to an open folder, and no symbolic link ever
//! followed (`openat` with `O_NOFOLLOW`, `mkdirat`, `unlinkat`,
//! `renameat`, `readdir` on the descriptor, `flock`). Working from the
//! folder's descriptor rather than its path means a link planted or a
//! folder swapped after the check cannot redirect a write.

use std::ffi::{CStr, CString, OsStr, OsString};
use std::fs::File;
use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::os::unix::ffi::{OsStrExt, OsStringExt};
use std::path::Path;

/// An open folder: the base of every call below.
#[derive(Debug)]
pub(crate) struct Dir {
    fd: OwnedFd,
}

/// What a name in a folder is, as `lstat` sees it (a link is a link).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Dir,
    File,
    Symlink,
    Other,
}

fn c_name(name: &OsStr) -> io::Result<CString> {
    CString::new(name.as_bytes()).map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "a name with a NUL byte"))
}

fn check(rc: libc::c_int) -> io::Result<libc::c_int> {
    if rc < 0 {
        Err(io::Error::last_os_error())
    } else {
        Ok(rc)
    }
}

/// Takes ownership of a descriptor a successful call just returned.
fn owned(fd: RawFd) -> OwnedFd {
    // SAFETY: `fd` was just returned by the kernel and nothing else owns it.
    unsafe { OwnedFd::from_raw_fd(fd) }
}

fn kind_of(mode: libc::mode_t) -> Kind {
    match mode & libc::S_IFMT {
        libc::S_IFDIR => Kind::Dir,
        libc::S_IFREG => Kind::File,
        libc::S_IFLNK => Kind::Symlink,
        _ => Kind::Other,
    }
}

const DIR_FLAGS: libc::c_int = libc::O_RDONLY | libc::O_DIRECTORY | libc::O_NOFOLLOW | libc::O_CLOEXEC;

impl Dir {
    /// Opens the folder `path`; fails (`ELOOP`) if its last component is
    /// a symbolic link, (`ENOTDIR`) if it is not a folder.
    pub(crate) fn open(path: &Path) -> io::Result<Dir> {
        let c = c_name(path.as_os_str())?;
        // SAFETY: `c` is a NUL-terminated string that outlives the call.
        let fd = check(unsafe { libc::open(c.as_ptr(), DIR_FLAGS) })?;
        Ok(Dir { fd: owned(fd) })
    }

    fn openat(&self, name: &OsStr, flags: libc::c_int, mode: libc::mode_t) -> io::Result<OwnedFd> {
        let c = c_name(name)?;
        // SAFETY: a valid descriptor and a NUL-terminated name; `mode` is
        // passed as the variadic `unsigned int` open expects.
        let fd = check(unsafe { libc::openat(self.fd.as_raw_fd(), c.as_ptr(), flags, libc::c_uint::from(mode)) })?;
        Ok(owned(fd))
    }

    /// The folder `name` inside this one, never through a link.
    pub(crate) fn open_dir(&self, name: &OsStr) -> io::Result<Dir> {
        Ok(Dir { fd: self.openat(name, DIR_FLAGS, 0)? })
    }

    /// The folder `name` inside this one, made if missing; an existing
    /// link of that name is refused, not followed.
    pub(crate) fn make_dir(&self, name: &OsStr) -> io::Result<Dir> {
        let c = c_name(name)?;
        // SAFETY: a valid descriptor and a NUL-terminated name.
        let made = check(unsafe { libc::mkdirat(self.fd.as_raw_fd(), c.as_ptr(), 0o777) });
        match made {
            Ok(_) => {}
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
        self.open_dir(name)
    }

    /// A new file `name` for writing: it must not exist, not even as a
    /// link (`O_EXCL` refuses one, `O_NOFOLLOW` as well).
    pub(crate) fn create_file(&self, name: &OsStr) -> io::Result<File> {
        let flags = libc::O_WRONLY | libc::O_CREAT | libc::O_EXCL | libc::O_NOFOLLOW | libc::O_CLOEXEC;
        Ok(File::from(self.openat(name, flags, 0o666)?))
    }

    /// The lock file `name`, created if missing or opened as it is (a
    /// run that died leaves one), but never through a link.
    pub(crate) fn open_lock(&self, name: &OsStr) -> io::Result<File> {
        let flags = libc::O_RDWR | libc::O_CREAT | libc::O_NOFOLLOW | libc::O_CLOEXEC;
        Ok(File::from(self.openat(name, flags, 0o644)?))
    }

    /// Renames `from` to `to` in this folder; a link at `to` is replaced,
    /// its target untouched.
    pub(crate) fn rename(&self, from: &OsStr, to: &OsStr) -> io::Result<()> {
        let (f, t) = (c_name(from)?, c_name(to)?);
        let fd = self.fd.as_raw_fd();
        // SAFETY: a valid descriptor and NUL-terminated names.
        check(unsafe { libc::renameat(fd, f.as_ptr(), fd, t.as_ptr()) }).map(drop)
    }

    /// Removes `name`: an empty folder if `dir`, else a file or a link
    /// (the link itself: `unlinkat` never follows one).
    pub(crate) fn remove(&self, name: &OsStr, dir: bool) -> io::Result<()> {
        let c = c_name(name)?;
        let flags = if dir { libc::AT_REMOVEDIR } else { 0 };
        // SAFETY: a valid descriptor and a NUL-terminated name.
        check(unsafe { libc::unlinkat(self.fd.as_raw_fd(), c.as_ptr(), flags) }).map(drop)
    }

    fn stat(&self, name: &OsStr) -> io::Result<libc::stat> {
        let c = c_name(name)?;
        // SAFETY: `stat` is plain old data, valid zeroed, filled in by the call.
        let mut st: libc::stat = unsafe { std::mem::zeroed() };
        // SAFETY: a valid descriptor, a NUL-terminated name, a live `st`.
        check(unsafe { libc::fstatat(self.fd.as_raw_fd(), c.as_ptr(), &mut st, libc::AT_SYMLINK_NOFOLLOW) })?;
        Ok(st)
    }

    /// `name` is `file` (same device and inode); false if `name` is gone.
    pub(crate) fn is(&self, name: &OsStr, file: &File) -> io::Result<bool> {
        let here = match self.stat(name) {
            Ok(st) => st,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(false),
            Err(e) => return Err(e),
        };
        // SAFETY: as in `stat`.
        let mut st: libc::stat = unsafe { std::mem::zeroed() };
        // SAFETY: a valid descriptor and a live `st`.
        check(unsafe { libc::fstat(file.as_raw_fd(), &mut st) })?;
        Ok(here.st_dev == st.st_dev && here.st_ino == st.st_ino)
    }

    /// Every name in the folder (`.` and `..` aside) with its kind; a name
    /// gone between the listing and its `lstat` is left out.
    pub(crate) fn entries(&self) -> io::Result<Vec<(OsString, Kind)>> {
        let mut names = Vec::new();
        // `closedir` closes the descriptor it is given: give it a copy.
        // SAFETY: a valid descriptor.
        let copy = check(unsafe { libc::fcntl(self.fd.as_raw_fd(), libc::F_DUPFD_CLOEXEC, 0) })?;
        // SAFETY: `copy` is an open folder descriptor, owned by the stream
        // from here on (closed with it, or here if the call failed).
        let stream = unsafe { libc::fdopendir(copy) };
        if stream.is_null() {
            let e = io::Error::last_os_error();
            drop(owned(copy));
            return Err(e);
        }
        // The copy shares the original's offset: start from the top even
        // if this folder was listed before.
        // SAFETY: `stream` is a live stream.
        unsafe { libc::rewinddir(stream) };
        let result = loop {
            // SAFETY: errno is this thread's; readdir reports an error only
            // through it, so it is cleared first.
            unsafe { *libc::__errno_location() = 0 };
            // SAFETY: `stream` is a live stream; the entry it returns stays
            // valid until the next readdir on it, and is copied before that.
            let entry = unsafe { libc::readdir(stream) };
            if entry.is_null() {
                let e = io::Error::last_os_error();
                break if e.raw_os_error() == Some(0) { Ok(()) } else { Err(e) };
            }
            // SAFETY: `d_name` is NUL-terminated within the entry.
            let name = unsafe { CStr::from_ptr((*entry).d_name.as_ptr()) };
            let name = name.to_bytes();
            if name != b"." && name != b".." {
                names.push(OsString::from_vec(name.to_vec()));
            }
        };
        // SAFETY: `stream` is live and closed once, here.
        unsafe { libc::closedir(stream) };
        result?;
        let mut out = Vec::with_capacity(names.len());
        for name in names {
            match self.stat(&name) {
                Ok(st) => out.push((name, kind_of(st.st_mode))),
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            }
        }
        Ok(out)
    }
}

/// An exclusive `flock` on `file` if nobody holds one: `Ok(false)` at once
/// if another open file description does. The kernel drops it when the
/// last descriptor closes, so a run that dies leaves no lock behind.
pub(crate) fn try_lock(file: &File) -> io::Result<bool> {
    // SAFETY: a valid descriptor.
    match check(unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) }) {
        Ok(_) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::WouldBlock => Ok(false),
        Err(e) => Err(e),
    }
}
