//! What the machine lets a run use, checked before the work starts: how much memory can really be had, and how
//! large an input file or image may be.
//!
//! The memory probe ([`memory_limit`], and [`check_memory`] on top of it) is the library's one read of the
//! operating system: everything else it reads is a file it is handed a path to (or text, or a `Read`), plus the
//! `REVOLVE_LANES` environment variable and the CPU's features when the renderer picks its lane width
//! ([`crate::raster::LaneChoice::Auto`]). [`crate::revolve()`] consults the probe before allocating a mesh's
//! buffers. An allocation that fails aborts the process and a process over its cgroup's limit
//! is killed, so work too large is refused with its size and the limit instead.
//!
//! **Memory** ([`memory_limit`]) is the least of: physical memory plus swap (`MemTotal + SwapTotal`); what is
//! available now (`MemAvailable + SwapFree`); the cgroup's limit (v2 `memory.max`, v1
//! `memory.limit_in_bytes`), less what the cgroup already uses; and the address space `RLIMIT_AS` leaves
//! (`Max address space` less the process's `VmSize`). Each comes from Linux's text files under `/proc` and
//! `/sys/fs/cgroup`; where none can be read (another OS) there is no limit but the allocator's.
//!
//! **Input files** are read with a cap ([`read_text`]): a profile or a scene larger than its cap, or a device
//! such as `/dev/zero` that never ends, is refused after reading at most the cap, not read until memory runs out.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// The largest width or height of an image in pixels: a scene's `[image]` size, `render --width`/`--height`,
/// [`RenderOptions::validate`](crate::RenderOptions::validate), and the pixel count of a comparison or term sheet
/// (at most `MAX_IMAGE_SIZE²`). A 16384² image is already 3 GiB of `f32` pixels.
pub const MAX_IMAGE_SIZE: u32 = 16384;
/// Samples per pixel along one side at the most (16 samples per pixel: a 4 × 4 grid).
pub const MAX_SAMPLE_GRID: u32 = 4;
/// The largest side the rasterizer draws: the largest image at the most samples, `4 × 16384`. Keeps every
/// fixed-point edge function far inside `i64`; the rasterizer and the reference image clamp larger sizes.
pub const MAX_RASTER_SIZE: u32 = MAX_SAMPLE_GRID * MAX_IMAGE_SIZE;

/// The largest profile file read: 1 GiB, thirty times the text of a ten-million-point profile.
pub const MAX_PROFILE_BYTES: u64 = 1 << 30;
/// The largest scene file read: 16 MiB (a scene is a few hundred bytes; ten thousand lights fit in 2 MiB).
pub const MAX_SCENE_BYTES: u64 = 16 << 20;
/// The largest OBJ file read: 8 GiB.
pub const MAX_OBJ_BYTES: u64 = 8 << 30;

/// Reads the file at `path`, refusing a device and a file larger than `limit` bytes (after reading at most
/// `limit + 1`). The error's kind is `InvalidData` for a device or a file too large.
pub fn read_bytes(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    let file = File::open(path)?;
    // A device (`/dev/zero`, `/dev/urandom`) is no file to read: refused before reading, not after the cap.
    // Pipes (`/dev/stdin`, a FIFO) are read, up to the cap.
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let kind = file.metadata()?.file_type();
        if kind.is_char_device() || kind.is_block_device() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                "a device, not a regular file",
            ));
        }
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "larger than {} MiB, the most revolve reads from such a file",
                limit >> 20
            ),
        ));
    }
    Ok(bytes)
}

/// [`read_bytes`] as UTF-8 text; the error's kind is `InvalidData` for text that is not UTF-8.
pub fn read_text(path: &Path, limit: u64) -> io::Result<String> {
    String::from_utf8(read_bytes(path, limit)?).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// A `key: N kB` value of `/proc/meminfo` or `/proc/self/status`, in bytes.
fn kib_field(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let n: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(n.saturating_mul(1024))
}

/// A number in a cgroup file (`max` or a huge value means none).
fn cgroup_number(path: &str) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: u64 = text.trim().parse().ok()?;
    // cgroup v1 writes "no limit" as a page-rounded i64::MAX.
    (v < (1u64 << 62)).then_some(v)
}

/// The cgroup's memory limit less its current use, v2 first, then v1.
fn cgroup_room() -> Option<u64> {
    // v2: the process's cgroup path is the one line `0::/path` of /proc/self/cgroup.
    if let Ok(text) = std::fs::read_to_string("/proc/self/cgroup") {
        for line in text.lines() {
            if let Some(rel) = line.strip_prefix("0::") {
                let base = format!("/sys/fs/cgroup{}", rel.trim_end_matches('/'));
                // The limit may be set on an ancestor: walk up to the root.
                let mut dir = base.as_str();
                let mut room: Option<u64> = None;
                loop {
                    if let Some(max) = cgroup_number(&format!("{dir}/memory.max")) {
                        let used = cgroup_number(&format!("{dir}/memory.current")).unwrap_or(0);
                        let r = max.saturating_sub(used);
                        room = Some(room.map_or(r, |x| x.min(r)));
                    }
                    match dir.rfind('/') {
                        Some(i) if i >= "/sys/fs/cgroup".len() => dir = &dir[..i],
                        _ => break,
                    }
                }
                return room;
            }
        }
    }
    let max = cgroup_number("/sys/fs/cgroup/memory/memory.limit_in_bytes")?;
    let used = cgroup_number("/sys/fs/cgroup/memory/memory.usage_in_bytes").unwrap_or(0);
    Some(max.saturating_sub(used))
}

/// The address space `RLIMIT_AS` still leaves this process.
fn address_space_room() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..]
        .split_whitespace()
        .next()?;
    let max: u64 = soft.parse().ok()?; // "unlimited" does not parse: no limit
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    Some(max.saturating_sub(kib_field(&status, "VmSize:").unwrap_or(0)))
}

/// The most memory this process can expect to allocate now, in bytes (module docs), or `None` where nothing
/// says.
pub fn memory_limit() -> Option<u64> {
    let mut least: Option<u64> = None;
    let mut take = |v: Option<u64>| {
        if let Some(v) = v {
            least = Some(least.map_or(v, |l| l.min(v)));
        }
    };
    if let Ok(info) = std::fs::read_to_string("/proc/meminfo") {
        let total = kib_field(&info, "MemTotal:");
        let swap = kib_field(&info, "SwapTotal:").unwrap_or(0);
        take(total.map(|t| t.saturating_add(swap)));
        let available = kib_field(&info, "MemAvailable:");
        let swap_free = kib_field(&info, "SwapFree:").unwrap_or(0);
        take(available.map(|a| a.saturating_add(swap_free)));
    }
    take(cgroup_room());
    take(address_space_room());
    least
}

/// Refuses `bytes` of new buffers when they exceed [`memory_limit`] or cannot be reserved in one piece: `Err`
/// with the limit (or `None` when the limit is unknown and only the reservation failed).
pub fn check_memory(bytes: u64) -> Result<(), Option<u64>> {
    let limit = memory_limit();
    if limit.is_some_and(|l| bytes > l) {
        return Err(limit);
    }
    // Where the limit is unknown or not reached, ask the allocator for the address space in one piece and free
    // it untouched (a map and an unmap, no page touched).
    match usize::try_from(bytes) {
        Ok(b) if Vec::<u8>::new().try_reserve_exact(b).is_ok() => Ok(()),
        _ => Err(limit),
    }
}
