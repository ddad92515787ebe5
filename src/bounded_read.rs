//! Reading a whole file without trusting its size: every file rtx reads
//! whole (scene, texture, tile, diff image) goes through
//! [`read_at_most`], so an endless or huge input (`/dev/zero`) stops at a
//! documented limit instead of exhausting memory.

use std::io::Read;

/// All of `reader` if it holds at most `limit` bytes, `None` if it holds
/// more (only `limit + 1` bytes are ever read).
pub fn read_at_most(reader: impl Read, limit: u64) -> std::io::Result<Option<Vec<u8>>> {
    let mut bytes = Vec::new();
    reader.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    Ok((bytes.len() as u64 <= limit).then_some(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_one_byte_past_the_limit() {
        assert_eq!(read_at_most(&b"abc"[..], 3).expect("read"), Some(b"abc".to_vec()));
        assert_eq!(read_at_most(&b"abcd"[..], 3).expect("read"), None);
        assert_eq!(read_at_most(std::io::repeat(0), 1000).expect("read"), None);
    }
}
