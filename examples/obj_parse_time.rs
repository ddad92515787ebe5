//! Times `tobj` alone on an OBJ file, with the options rtx uses, as the
//! baseline for rtx's own mesh loading (`benches/meshes.sh`).
//!
//! `cargo run --release --example obj_parse_time -- FILE.obj`

use std::io::BufReader;
use std::time::Instant;

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: obj_parse_time FILE.obj");
        std::process::exit(2);
    };
    let started = Instant::now();
    let file = match std::fs::File::open(&path) {
        Ok(file) => file,
        Err(error) => {
            eprintln!("cannot open {path}: {error}");
            std::process::exit(2);
        }
    };
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let loaded = tobj::load_obj_buf(&mut BufReader::new(file), &options, |_| {
        Ok((Vec::new(), std::collections::HashMap::new()))
    });
    let seconds = started.elapsed().as_secs_f64();
    match loaded {
        Ok((models, _)) => {
            let triangles: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
            println!("tobj: {triangles} triangles in {seconds:.3} s");
        }
        Err(error) => {
            eprintln!("{error}");
            std::process::exit(1);
        }
    }
}
