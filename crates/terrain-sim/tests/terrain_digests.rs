//! Every generator's terrain, bit for bit: a 64-bit FNV-1a digest of the
//! grid (dimensions, cell size, placement, every altitude's bits) and of the
//! name and parameters it reports, pinned for the defaults and a few
//! non-default specs. A refactor of the generators must leave these alone.

use terrain_sim::dem::{parse_dem, DemOptions};
use terrain_sim::{Terrain, TerrainSpec};

fn fnv(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

fn digest(t: &Terrain) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    fnv(&mut h, &(t.rows() as u64).to_le_bytes());
    fnv(&mut h, &(t.cols() as u64).to_le_bytes());
    for v in [t.cell_in(), t.x0_in(), t.y0_in()] {
        fnv(&mut h, &v.to_bits().to_le_bytes());
    }
    for a in t.altitudes() {
        fnv(&mut h, &a.to_bits().to_le_bytes());
    }
    fnv(&mut h, t.name().as_bytes());
    for p in t.params() {
        fnv(&mut h, p.name.as_bytes());
        fnv(&mut h, b"=");
        fnv(&mut h, p.value.as_bytes());
        fnv(&mut h, b";");
    }
    h
}

fn spec_digest(spec: &str, seed: Option<u64>) -> u64 {
    let mut s = TerrainSpec::parse(spec).unwrap();
    if let Some(seed) = seed {
        s.set_seed(seed);
    }
    digest(&s.build().unwrap())
}

#[test]
fn generated_terrains_are_unchanged() {
    let cases: [(&str, Option<u64>, u64); 14] = [
        ("thesis", None, 0xf30e26fa5193ab4d),
        ("thesis:single_precision=false", None, 0x9c865422cf77b2c9),
        ("thesis:size=40,cell_in=3", None, 0xc036884c4ca88d1a),
        ("flat", None, 0x5830b0ff492363f0),
        ("flat:altitude_in=-5,rows=7,cols=9", None, 0x5b575eda5667f088),
        ("plane", None, 0xae03fc0cb233ae5b),
        ("plane:slope_x=-0.3,slope_y=0.2,altitude_in=4", None, 0x61d50a0df4c221ce),
        ("ridges", None, 0x84d4a14eb95a61c2),
        ("ridges:azimuth_deg=0,period_in=60", None, 0x18c3dc856835e56e),
        ("ripples", None, 0x282a4c8fef973657),
        ("ripples:count=8", Some(3), 0x77fc8a27bc241edc),
        ("fbm", None, 0x787b0ef27a241d93),
        ("fbm:octaves=6,gain=0.6", Some(2), 0x737ac316b687758b),
        ("fbm:rows=50,cols=70,cell_in=4", Some(9), 0xf4a7a6bf31a553f2),
    ];
    let got: Vec<String> =
        cases.iter().map(|(s, seed, _)| format!("{s} {seed:?} {:#018x}", spec_digest(s, *seed))).collect();
    let want: Vec<String> = cases.iter().map(|(s, seed, d)| format!("{s} {seed:?} {d:#018x}")).collect();
    assert_eq!(got, want);
}

#[test]
fn dem_terrains_are_unchanged() {
    let text = "ncols 4\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 30\nNODATA_value -9999\n\
                101.5 102 103 99\n104 -9999 106 100.25\n98 97 96.5 95\n";
    let path = std::path::Path::new("t.asc");
    let cases = [
        (DemOptions::default(), 0x759b908e59f4f539u64),
        (DemOptions { cell_in: 12.0, vertical_scale: 2.5, subtract_mean: false }, 0x14b814e73b6d1201),
    ];
    for (options, want) in cases {
        let got = digest(&parse_dem(text, path, &options).unwrap());
        assert_eq!(format!("{got:#018x}"), format!("{want:#018x}"), "{options:?}");
    }
}
