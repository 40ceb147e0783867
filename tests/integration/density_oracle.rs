//! `sph density` against an independent brute-force computation of the same
//! sums: its own kernel formulas (the published forms and constants), its own
//! minimum image, every pair.

use crate::common::sph;
use std::f64::consts::PI;
use std::path::Path;

/// The report's three kernels, written out independently of the library.
fn kernel(name: &str, dim: usize, r: f64, h: f64) -> f64 {
    let q = r / h;
    if q >= 1.0 {
        return 0.0;
    }
    let (c, f) = match name {
        "cubic" => {
            let f = (1.0 - q).powi(3) - 4.0 * (0.5 - q).max(0.0).powi(3);
            (if dim == 2 { 80.0 / (7.0 * PI) } else { 16.0 / PI }, f)
        }
        "wendland-c2" => ((if dim == 2 { 7.0 / PI } else { 21.0 / (2.0 * PI) }), (1.0 - q).powi(4) * (1.0 + 4.0 * q)),
        "wendland-c6" => (
            if dim == 2 { 78.0 / (7.0 * PI) } else { 1365.0 / (64.0 * PI) },
            (1.0 - q).powi(8) * (1.0 + 8.0 * q + 25.0 * q * q + 32.0 * q * q * q),
        ),
        other => panic!("the oracle knows no kernel {other}"),
    };
    c / h.powi(dim as i32) * f
}

/// Minimum-image distance in the periodic box [0, side)^dim.
fn distance(a: &[f64], b: &[f64], side: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let mut d = (x - y).abs();
            if d > side / 2.0 {
                d = side - d;
            }
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

struct Case {
    kernel: String,
    h: f64,
    ids: Vec<u64>,
    positions: Vec<Vec<f64>>,
    densities: Vec<f64>,
}

/// particles.csv grouped by (kernel, H).
fn read_cases(dir: &Path, dim: usize) -> Vec<Case> {
    let text = std::fs::read_to_string(dir.join("particles.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let expect = ["kernel,H,id,x", ",y", ",z"][..dim].concat() + ",density";
    assert_eq!(header, expect);
    let mut cases: Vec<Case> = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let (kernel, h) = (f[0].to_string(), f[1].parse::<f64>().unwrap());
        if cases.last().is_none_or(|c| c.kernel != kernel || c.h != h) {
            cases.push(Case { kernel, h, ids: vec![], positions: vec![], densities: vec![] });
        }
        let case = cases.last_mut().unwrap();
        case.ids.push(f[2].parse().unwrap());
        case.positions.push(f[3..3 + dim].iter().map(|v| v.parse().unwrap()).collect());
        case.densities.push(f[3 + dim].parse().unwrap());
    }
    cases
}

/// Checks every case against the double sum, and summary.csv against the cases.
fn check_against_oracle(dir: &Path, dim: usize, side: f64, expected_cases: usize) {
    let cases = read_cases(dir, dim);
    assert_eq!(cases.len(), expected_cases);
    let n = cases[0].positions.len();
    let mass = side.powi(dim as i32) / n as f64;
    for case in &cases {
        for i in 0..n {
            let expect: f64 = (0..n)
                .map(|j| {
                    mass * kernel(&case.kernel, dim, distance(&case.positions[i], &case.positions[j], side), case.h)
                })
                .sum();
            let got = case.densities[i];
            assert!(
                ((got - expect) / expect).abs() < 1e-10,
                "{} H = {}: particle {} has density {got}, the oracle {expect}",
                case.kernel,
                case.h,
                case.ids[i]
            );
        }
    }
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = summary.lines();
    assert_eq!(lines.next().unwrap(), "kernel,H,mean_neighbours,mean_density,rms_error,min_density,max_density");
    for (line, case) in lines.zip(&cases) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], case.kernel);
        assert_eq!(f[1].parse::<f64>().unwrap(), case.h);
        let v: Vec<f64> = f[2..].iter().map(|x| x.parse().unwrap()).collect();
        let neighbours = (0..n)
            .map(|i| {
                (0..n).filter(|&j| j != i && distance(&case.positions[i], &case.positions[j], side) < case.h).count()
            })
            .sum::<usize>() as f64
            / n as f64;
        let mean = case.densities.iter().sum::<f64>() / n as f64;
        let rms = (case.densities.iter().map(|d| (d - 1.0).powi(2)).sum::<f64>() / n as f64).sqrt();
        let min = case.densities.iter().copied().fold(f64::INFINITY, f64::min);
        let max = case.densities.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // Neighbour counts at exactly H on a lattice depend on the rounding of r, not r²: allow one pair in a thousand.
        assert!((v[0] - neighbours).abs() <= 1e-3 * neighbours.max(1.0), "{line}: neighbours {neighbours}");
        assert!((v[1] - mean).abs() < 1e-12 * mean, "{line}: mean {mean}");
        assert!((v[2] - rms).abs() < 1e-9 * rms.max(1e-6) + 1e-15, "{line}: rms {rms}");
        assert_eq!((v[3], v[4]), (min, max), "{line}");
    }
}

#[test]
fn the_reports_experiment_2d_32x32_matches_the_oracle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let result = sph(&["density", "--dim", "2", "--n", "32", "--out", out.to_str().unwrap()]);
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    // The report's sweep without its end points: 38 radii, three kernels.
    check_against_oracle(&out, 2, 1.0, 3 * 38);
    for png in ["density_error.png", "density_map.png"] {
        assert_eq!(&std::fs::read(out.join(png)).unwrap()[1..4], b"PNG");
    }
}

#[test]
fn a_3d_16_cubed_lattice_matches_the_oracle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let result = sph(&[
        "density",
        "--dim",
        "3",
        "--n",
        "16",
        "--h",
        "0:0.5:9",
        "--sigma",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    check_against_oracle(&out, 3, 1.0, 3 * 7);
}

#[test]
fn positions_read_from_files_match_the_oracle() {
    let dir = tempfile::tempdir().unwrap();
    // Scattered positions in a box of side 2, as CSV and as a text snapshot.
    let positions: Vec<[f64; 2]> = (0..400u64)
        .map(|k| [((k * 7919) % 997) as f64 / 997.0 * 2.0, ((k * 104729) % 991) as f64 / 991.0 * 2.0])
        .collect();
    let csv: String =
        std::iter::once("x,y\n".to_string()).chain(positions.iter().map(|p| format!("{},{}\n", p[0], p[1]))).collect();
    let csv_path = dir.path().join("points.csv");
    std::fs::write(&csv_path, csv).unwrap();
    let text: String = positions
        .iter()
        .enumerate()
        .map(|(k, p)| format!("Particle #: {}\nmass: 1\nposition:\n\tx: {}\n\ty: {}\ndensity: 0\n", k + 1, p[0], p[1]))
        .collect();
    let text_path = dir.path().join("points.txt");
    std::fs::write(&text_path, text).unwrap();
    for (k, file) in [csv_path, text_path].iter().enumerate() {
        let out = dir.path().join(format!("run{k}"));
        let result = sph(&[
            "density",
            "--positions",
            file.to_str().unwrap(),
            "--box",
            "2",
            "--h",
            "0.1:0.6:4",
            "--kernels",
            "cubic,wendland-c6",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
        check_against_oracle(&out, 2, 2.0, 2 * 4);
    }
}
