//! Embeds a build id in the binary for image provenance: the git commit
//! where the sources are a clean git checkout, else (or additionally, when
//! the sources differ from the commit) a hash of the sources, so that any
//! renderer change shows in `rtx diff`.

use std::path::Path;
use std::process::Command;

fn fnv1a(hash: &mut u64, bytes: &[u8]) {
    for byte in bytes {
        *hash ^= u64::from(*byte);
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

fn hash_tree(path: &Path, hash: &mut u64) {
    let Ok(entries) = std::fs::read_dir(path) else {
        return;
    };
    let mut paths: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            hash_tree(&path, hash);
        } else if path.extension().is_some_and(|e| e == "rs") {
            fnv1a(hash, path.to_string_lossy().as_bytes());
            if let Ok(bytes) = std::fs::read(&path) {
                fnv1a(hash, &bytes);
            }
        }
    }
}

fn main() {
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    hash_tree(Path::new("src"), &mut hash);
    if let Ok(bytes) = std::fs::read("Cargo.toml") {
        fnv1a(&mut hash, &bytes);
    }
    let sources = format!("src-{hash:016x}");
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let id = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(commit)
            if git(&["status", "--porcelain", "--", "src", "Cargo.toml"]).is_some_and(|s| s.is_empty()) =>
        {
            format!("git-{commit}")
        }
        Some(commit) => format!("git-{commit}+{sources}"),
        None => sources,
    };
    println!("cargo:rustc-env=RTX_BUILD_ID={id}");
}
