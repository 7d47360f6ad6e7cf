//! Data-array codecs: raw, ZIP (zlib) and blosc 1.x (lz4 or zlib inside, byte shuffle).
//!
//! The output size is always the `expected` byte count the tree implies (a mask popcount or the
//! node size times the element size), never a size read from the file: a stream that decodes to
//! any other length is an error, and decoding stops after `expected + 1` bytes (no zip bombs).

use super::cursor::Cursor;
use crate::Result;
use std::io::Read;

/// Compression flag: ZIP (zlib) for data arrays.
pub const ZIP: u32 = 0x1;
/// Compression flag: only active values (plus a few inactive ones) are stored.
pub const ACTIVE_MASK: u32 = 0x2;
/// Compression flag: blosc for data arrays (takes precedence over ZIP).
pub const BLOSC: u32 = 0x4;

/// Reads one data array of exactly `expected` bytes, compressed per `flags`.
pub fn read_array(c: &mut Cursor<'_>, flags: u32, expected: usize) -> Result<Vec<u8>> {
    if flags & (ZIP | BLOSC) == 0 {
        return Ok(c.bytes(expected, "value array")?.to_vec());
    }
    let at = c.offset();
    let size = c.i64("compressed array size")?;
    if size <= 0 {
        let raw = size.unsigned_abs();
        if raw != expected as u64 {
            return Err(c.err_at(
                at,
                format!("uncompressed array holds {raw} bytes, expected {expected}"),
            ));
        }
        return Ok(c.bytes(expected, "value array")?.to_vec());
    }
    if size as u64 > c.remaining() as u64 {
        return Err(c.err_at(
            at,
            format!(
                "compressed array size {size} is larger than the {} bytes left",
                c.remaining()
            ),
        ));
    }
    let payload = c.bytes(size as usize, "compressed array")?;
    let decoded = if flags & BLOSC != 0 {
        blosc_decode(payload, expected)
    } else {
        zlib_decode(payload, expected)
    };
    decoded.map_err(|m| c.err_at(at, m))
}

/// Inflates a zlib stream that must yield exactly `expected` bytes.
pub fn zlib_decode(input: &[u8], expected: usize) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(expected);
    let mut dec = flate2::read::ZlibDecoder::new(input).take(expected as u64 + 1);
    dec.read_to_end(&mut out)
        .map_err(|e| format!("zlib stream is corrupt: {e}"))?;
    if out.len() != expected {
        return Err(format!(
            "zlib stream inflates to {}{} bytes, expected {expected}",
            out.len(),
            if out.len() > expected { "+" } else { "" }
        ));
    }
    Ok(out)
}

fn le32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Decodes one blosc1 chunk (the whole of `chunk`) to exactly `expected` bytes.
pub fn blosc_decode(chunk: &[u8], expected: usize) -> std::result::Result<Vec<u8>, String> {
    if chunk.len() < 16 {
        return Err(format!(
            "blosc chunk of {} bytes is shorter than its header",
            chunk.len()
        ));
    }
    let (version, flags, typesize) = (chunk[0], chunk[2], chunk[3] as usize);
    let nbytes = le32(chunk, 4) as usize;
    let blocksize = le32(chunk, 8) as usize;
    let cbytes = le32(chunk, 12) as usize;
    if nbytes != expected {
        return Err(format!(
            "blosc chunk holds {nbytes} bytes, expected {expected}"
        ));
    }
    if cbytes != chunk.len() {
        return Err(format!(
            "blosc chunk says {cbytes} bytes but the array holds {}",
            chunk.len()
        ));
    }
    if nbytes == 0 {
        return Ok(Vec::new());
    }
    if version != 2 {
        return Err(format!(
            "blosc format version {version} is not supported (need 2)"
        ));
    }
    if flags & 0x08 != 0 || typesize == 0 {
        return Err(format!(
            "blosc header is invalid (flags {flags:#04x}, typesize {typesize})"
        ));
    }
    if flags & 0x02 != 0 {
        if cbytes != nbytes + 16 {
            return Err(format!(
                "memcpyed blosc chunk has {cbytes} bytes for {nbytes}"
            ));
        }
        return Ok(chunk[16..].to_vec());
    }
    if flags & 0x04 != 0 {
        return Err("blosc bit-shuffle is not supported".into());
    }
    let codec = flags >> 5;
    if codec != 1 && codec != 3 {
        return Err(format!(
            "blosc compressor {codec} is not supported (lz4 and zlib are)"
        ));
    }
    if blocksize == 0 {
        return Err("blosc block size is 0".into());
    }
    let nblocks = nbytes.div_ceil(blocksize);
    let leftover = nbytes % blocksize;
    if 16 + 4 * nblocks as u64 as usize > cbytes || nblocks > cbytes {
        return Err(format!(
            "blosc block table of {nblocks} entries exceeds the chunk"
        ));
    }
    let mut out = vec![0u8; nbytes];
    let mut block = Vec::new();
    for b in 0..nblocks {
        let last_short = b + 1 == nblocks && leftover != 0;
        let bsize = if last_short { leftover } else { blocksize };
        let start = le32(chunk, 16 + 4 * b) as usize;
        if start < 16 + 4 * nblocks || start >= cbytes {
            return Err(format!(
                "blosc block {b} starts at {start}, outside the chunk"
            ));
        }
        let nsplits =
            if flags & 0x10 == 0 && typesize <= 16 && bsize / typesize >= 128 && !last_short {
                typesize
            } else {
                1
            };
        if bsize % nsplits != 0 {
            return Err(format!(
                "blosc block {b} of {bsize} bytes does not split {nsplits} ways"
            ));
        }
        let neb = bsize / nsplits;
        block.clear();
        block.resize(bsize, 0);
        let mut pos = start;
        for s in 0..nsplits {
            if pos + 4 > cbytes {
                return Err(format!(
                    "blosc block {b} split {s} header is past the chunk end"
                ));
            }
            let csize = le32(chunk, pos) as i32;
            pos += 4;
            if csize < 0 || csize as usize > cbytes - pos {
                return Err(format!(
                    "blosc block {b} split {s} size {csize} exceeds the chunk"
                ));
            }
            let src = &chunk[pos..pos + csize as usize];
            pos += csize as usize;
            let dst = &mut block[s * neb..(s + 1) * neb];
            if csize as usize == neb {
                dst.copy_from_slice(src);
            } else if codec == 1 {
                match lz4_flex::block::decompress_into(src, dst) {
                    Ok(n) if n == neb => {}
                    Ok(n) => {
                        return Err(format!(
                            "blosc block {b}: lz4 gave {n} bytes, expected {neb}"
                        ))
                    }
                    Err(e) => return Err(format!("blosc block {b}: lz4 data is corrupt: {e}")),
                }
            } else {
                let v = zlib_decode(src, neb).map_err(|e| format!("blosc block {b}: {e}"))?;
                dst.copy_from_slice(&v);
            }
        }
        let dst = &mut out[b * blocksize..b * blocksize + bsize];
        if flags & 0x01 != 0 && typesize > 1 {
            let q = bsize / typesize;
            for i in 0..q {
                for j in 0..typesize {
                    dst[i * typesize + j] = block[j * q + i];
                }
            }
            let tail = q * typesize;
            dst[tail..].copy_from_slice(&block[tail..]);
        } else {
            dst.copy_from_slice(&block);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(flags: u8, typesize: u8, nbytes: u32, blocksize: u32, cbytes: u32) -> Vec<u8> {
        let mut h = vec![2, 1, flags, typesize];
        for v in [nbytes, blocksize, cbytes] {
            h.extend(v.to_le_bytes());
        }
        h
    }

    #[test]
    fn memcpyed_and_empty_chunks() {
        let mut c = header(0x33, 4, 5, 5, 21);
        c.extend([1, 2, 3, 4, 5]);
        assert_eq!(blosc_decode(&c, 5).unwrap(), vec![1, 2, 3, 4, 5]);
        assert!(blosc_decode(&c, 6).is_err());
        let c = header(0x33, 4, 0, 1, 16);
        assert_eq!(blosc_decode(&c, 0).unwrap(), Vec::<u8>::new());
    }

    #[test]
    fn shuffled_lz4_round_trip() {
        // 1024 bytes of u32 data, shuffled with typesize 4, one block, 4 splits of 256 bytes.
        let data: Vec<u8> = (0..256u32).flat_map(|v| (v * 7).to_le_bytes()).collect();
        let q = data.len() / 4;
        let mut shuffled = vec![0u8; data.len()];
        for i in 0..q {
            for j in 0..4 {
                shuffled[j * q + i] = data[i * 4 + j];
            }
        }
        let mut body = Vec::new();
        for s in 0..4 {
            let comp = lz4_flex::block::compress(&shuffled[s * 256..(s + 1) * 256]);
            body.extend((comp.len() as u32).to_le_bytes());
            body.extend(comp);
        }
        let cbytes = 16 + 4 + body.len() as u32;
        let mut c = header(0x21, 4, 1024, 1024, cbytes);
        c.extend(20u32.to_le_bytes());
        c.extend(body);
        assert_eq!(blosc_decode(&c, 1024).unwrap(), data);
        // A corrupted block start is an error, not a panic.
        let mut bad = c.clone();
        bad[16] = 0xff;
        assert!(blosc_decode(&bad, 1024).is_err());
    }

    #[test]
    fn zlib_exact_length() {
        use flate2::write::ZlibEncoder;
        use std::io::Write;
        let mut e = ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        e.write_all(&[7u8; 1000]).unwrap();
        let z = e.finish().unwrap();
        assert_eq!(zlib_decode(&z, 1000).unwrap().len(), 1000);
        assert!(zlib_decode(&z, 999).is_err());
        assert!(zlib_decode(&z, 1001).is_err());
    }
}
