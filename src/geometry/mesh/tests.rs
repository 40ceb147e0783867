use super::*;
use crate::geometry::fill::{Lattice, Solid, clear_of, volume_points, wall_layers};
use crate::geometry::read_mesh;
use std::f64::consts::PI;

fn v3(x: f64, y: f64, z: f64) -> Vector<3> {
    Vector::new([x, y, z])
}

/// The cube `[0, 1]³` as 12 outward triangles.
fn cube() -> (Vec<Vector<3>>, Vec<[u32; 3]>) {
    let vertices = (0..8).map(|i| v3((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let faces = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    (vertices, faces)
}

/// The unit sphere as an icosahedron subdivided `levels` times, projected.
fn icosphere(levels: usize) -> Mesh<3> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<Vector<3>> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&v| {
        let v = Vector::new(v);
        v * (1.0 / v.norm())
    })
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut middle: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, vertices: &mut Vec<Vector<3>>| {
            *middle.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let m = (vertices[a as usize] + vertices[b as usize]) * 0.5;
                vertices.push(m * (1.0 / m.norm()));
                (vertices.len() - 1) as u32
            })
        };
        faces = faces
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (mid(a, b, &mut vertices), mid(b, c, &mut vertices), mid(c, a, &mut vertices));
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    Mesh::new("icosphere", vertices, faces).unwrap()
}

/// A torus of radii `big` and `small` about z, `n × m` quads as triangles.
fn torus(big: f64, small: f64, n: u32, m: u32) -> Mesh<3> {
    let mut vertices = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let (u, v) = (2.0 * PI * i as f64 / n as f64, 2.0 * PI * j as f64 / m as f64);
            let r = big + small * v.cos();
            vertices.push(v3(r * u.cos(), r * u.sin(), small * v.sin()));
        }
    }
    let at = |i: u32, j: u32| (i % n) * m + (j % m);
    let faces = (0..n)
        .flat_map(|i| {
            (0..m).flat_map(move |j| {
                [[at(i, j), at(i + 1, j), at(i + 1, j + 1)], [at(i, j), at(i + 1, j + 1), at(i, j + 1)]]
            })
        })
        .collect();
    Mesh::new("torus", vertices, faces).unwrap()
}

/// The volume of the lattice points inside, each worth `dx^D`.
fn lattice_volume<const D: usize>(mesh: &Mesh<D>, dx: f64) -> f64 {
    let lattice = Lattice { origin: Vector::splat(0.5 * dx), spacing: dx };
    volume_points(mesh, &lattice).unwrap().len() as f64 * dx.powi(D as i32)
}

#[test]
fn a_cube_is_closed_with_unit_volume_and_its_lattice_fills_it_exactly() {
    let (v, f) = cube();
    let mesh = Mesh::new("cube", v, f).unwrap();
    assert!((mesh.signed_volume() - 1.0).abs() < 1e-15);
    // A lattice offset by half a spacing puts 20³ points inside, none on a face.
    assert_eq!(volume_points(&mesh, &Lattice { origin: Vector::splat(0.025), spacing: 0.05 }).unwrap().len(), 8000);
    assert_eq!(mesh.normal(0), v3(0.0, 0.0, -1.0));
}

#[test]
fn a_sphere_and_a_torus_hold_their_volumes() {
    let sphere = icosphere(3);
    let exact = 4.0 / 3.0 * PI;
    assert!((sphere.signed_volume() - exact).abs() / exact < 0.01, "icosphere volume {}", sphere.signed_volume());
    let filled = lattice_volume(&sphere, 0.05);
    assert!((filled - sphere.signed_volume()).abs() / exact < 0.01, "sphere: lattice {filled}");
    let ring = torus(1.0, 0.4, 64, 32);
    let exact = 2.0 * PI * PI * 1.0 * 0.4 * 0.4;
    assert!((ring.signed_volume() - exact).abs() / exact < 0.01, "torus volume {}", ring.signed_volume());
    let filled = lattice_volume(&ring, 0.04);
    assert!((filled - ring.signed_volume()).abs() / exact < 0.015, "torus: lattice {filled} against {exact}");
    // The hole is outside.
    assert!(ring.winding_number(Vector::zeros()).abs() < 1e-9);
}

#[test]
fn polygons_in_2d_hold_their_areas() {
    let square =
        Mesh::<2>::polygon("square", [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]].map(Vector::new).to_vec())
            .unwrap();
    // Given clockwise, turned counter-clockwise.
    assert!((square.signed_volume() - 1.0).abs() < 1e-15);
    assert_eq!(lattice_volume(&square, 0.01), 1.0);
    let n = 400;
    let circle: Vec<Vector<2>> =
        (0..n).map(|k| 2.0 * PI * k as f64 / n as f64).map(|a| Vector::new([a.cos(), a.sin()])).collect();
    let disc = Mesh::polygon("circle", circle).unwrap();
    assert!((lattice_volume(&disc, 0.01) - PI).abs() / PI < 0.002);
    assert!((disc.normal(0).norm() - 1.0).abs() < 1e-12 && disc.normal(0)[0] > 0.99, "{:?}", disc.normal(0));
}

#[test]
fn open_inside_out_empty_and_broken_meshes() {
    let (v, mut f) = cube();
    let inverted: Vec<[u32; 3]> = f.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let turned = Mesh::new("inverted", v.clone(), inverted).unwrap();
    assert!((turned.signed_volume() - 1.0).abs() < 1e-15, "an inside-out mesh is turned outward");
    f.pop();
    let e = Mesh::new("holed.stl", v.clone(), f.clone()).unwrap_err();
    assert!(matches!(e, MeshError::Open { open: 3, misfit: 0, .. }), "{e}");
    assert!(e.to_string().starts_with("mesh holed.stl: it is not closed"), "{e}");
    let mut flipped = f.clone();
    let last = cube().1[11];
    flipped.push([last[0], last[1], last[2]]);
    flipped[0] = [flipped[0][0], flipped[0][2], flipped[0][1]];
    assert!(matches!(Mesh::new("flipped", v.clone(), flipped).unwrap_err(), MeshError::Open { misfit: 3, .. }));
    assert!(matches!(Mesh::<3>::new("empty", v.clone(), Vec::new()).unwrap_err(), MeshError::Empty(_)));
    let mut nan = v.clone();
    nan[3] = v3(f64::NAN, 0.0, 0.0);
    let e = Mesh::new("nan.obj", nan, cube().1).unwrap_err();
    assert!(matches!(e, MeshError::NotFinite { vertex: 3, .. }), "{e}");
    let e = Mesh::new("index", v.clone(), vec![[0, 1, 8]]).unwrap_err();
    assert!(e.to_string().contains("names vertex 8"), "{e}");
    assert!(Mesh::<2>::polygon("two", vec![Vector::zeros(), Vector::new([1.0, 0.0])]).is_err());
}

#[test]
fn transforms_scale_rotate_and_translate() {
    let (v, f) = cube();
    let mesh = Mesh::new("cube", v, f).unwrap();
    let t = Transform { scale: v3(2.0, 1.0, 0.5), axis: [0.0, 0.0, 1.0], degrees: 90.0, translate: v3(1.0, 2.0, 3.0) };
    let placed = mesh.transformed(&t).unwrap();
    assert!((placed.signed_volume() - 1.0).abs() < 1e-12);
    let (lo, hi) = placed.bounds();
    // x ∈ [0, 2] turned a quarter about z is y ∈ [0, 2], x ∈ [−1, 0]; then translated.
    for (found, expected) in [(lo, v3(0.0, 2.0, 3.0)), (hi, v3(1.0, 4.0, 3.5))] {
        assert!((found - expected).norm() < 1e-12, "{found:?} against {expected:?}");
    }
    let tilted = mesh.transformed(&Transform { axis: [1.0, 1.0, 1.0], degrees: 120.0, ..Default::default() }).unwrap();
    // A third of a turn about the diagonal maps x to y.
    assert!((tilted.vertices[1] - v3(0.0, 1.0, 0.0)).norm() < 1e-12, "{:?}", tilted.vertices[1]);
    for bad in [
        Transform { scale: v3(0.0, 1.0, 1.0), ..Default::default() },
        Transform { axis: [0.0; 3], degrees: 10.0, ..Default::default() },
        Transform { degrees: f64::NAN, ..Default::default() },
    ] {
        assert!(matches!(mesh.transformed(&bad).unwrap_err(), MeshError::Transform { .. }));
    }
}

#[test]
fn the_bins_find_the_closest_face_as_a_search_of_every_face_does() {
    let sphere = icosphere(2);
    let bins = FaceBins::new(&sphere, 0.1);
    let mut checked = 0;
    for k in 0..2000 {
        let (s, t, u) =
            ((k as f64 * 0.618_034).fract(), (k as f64 * 0.754_877).fract(), (k as f64 * 0.569_840).fract());
        let p = v3(2.6 * s - 1.3, 2.6 * t - 1.3, 2.6 * u - 1.3);
        let brute = (0..sphere.faces.len())
            .map(|f| ((p - closest_on_face(p, &sphere.face(f))).norm(), f))
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
        match bins.closest_within(p, 0.15) {
            Some(c) => {
                assert_eq!((c.distance, c.face), brute, "at {p:?}");
                checked += 1;
            }
            None => assert!(brute.0 > 0.15, "at {p:?}: a face at {} was missed", brute.0),
        }
    }
    assert!(checked > 200, "only {checked} points near the surface");
}

#[test]
fn wall_layers_fill_a_shell_of_the_given_depth_with_normals_into_the_fluid() {
    let (v, f) = cube();
    let cube = Mesh::new("cube", v, f).unwrap();
    let dx = 0.05;
    let lattice = Lattice { origin: Vector::splat(0.5 * dx), spacing: dx };
    let depth = 3.0 * dx;
    // An obstacle: layers inside the cube, three points deep.
    let inside = wall_layers(&cube, &lattice, depth, Solid::Inside);
    assert_eq!(inside.position.len(), 8000 - 14usize.pow(3));
    for k in 0..inside.position.len() {
        let p = inside.position[k];
        assert!(cube.winding_number(p) > 0.5 && inside.depth[k] <= depth);
        let n = inside.normal[k];
        assert!((n.norm() - 1.0).abs() < 1e-12);
        // The normal points out of the nearest face, towards the fluid outside.
        assert!(cube.winding_number(p + n * (inside.depth[k] + 1e-6)) < 0.5, "{p:?} {n:?}");
    }
    // A tank: the same cube as a cavity, with its walls outside.
    let outside = wall_layers(&cube, &lattice, depth, Solid::Outside);
    assert_eq!(outside.position.len(), 26usize.pow(3) - 20usize.pow(3) - corner_misses(depth, dx));
    for k in 0..outside.position.len() {
        let (p, n) = (outside.position[k], outside.normal[k]);
        assert!(cube.winding_number(p) < 0.5);
        assert!(cube.winding_number(p + n * (outside.depth[k] + 1e-6)) > 0.5, "{p:?} {n:?} into the tank");
    }
    // Fluid points clear of the walls by more than the outer layer's half spacing.
    let fluid = volume_points(&cube, &lattice).unwrap();
    let clear = clear_of(&cube, &fluid, 0.6 * dx);
    assert_eq!(clear.iter().filter(|&&c| c).count(), 18usize.pow(3));
}

/// The points of the 3-deep shell outside a cube's corners and edges that are
/// farther than `depth` from the cube (its rounded corners and edges).
fn corner_misses(depth: f64, dx: f64) -> usize {
    let offsets: Vec<f64> = (0..3).map(|k| (k as f64 + 0.5) * dx).collect();
    let mut edges = 0;
    for &a in &offsets {
        for &b in &offsets {
            if (a * a + b * b).sqrt() > depth {
                edges += 1;
            }
        }
    }
    let mut corners = 0;
    for &a in &offsets {
        for &b in &offsets {
            for &c in &offsets {
                if (a * a + b * b + c * c).sqrt() > depth {
                    corners += 1;
                }
            }
        }
    }
    // 12 edges of 20 points each, 8 corners.
    12 * 20 * edges + 8 * corners
}

#[test]
fn obj_and_stl_files_ascii_and_binary_read_as_the_same_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = cube();
    let mut obj = String::new();
    for p in &v {
        obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    // Quads, triangulated on reading.
    for q in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
        obj.push_str(&format!("f {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1));
    }
    let obj_path = dir.path().join("cube.obj");
    std::fs::write(&obj_path, obj).unwrap();
    let mut ascii = String::from("solid cube\n");
    for t in &f {
        ascii.push_str("facet normal 0 0 0\nouter loop\n");
        for &i in t {
            let p = v[i as usize];
            ascii.push_str(&format!("vertex {} {} {}\n", p[0], p[1], p[2]));
        }
        ascii.push_str("endloop\nendfacet\n");
    }
    ascii.push_str("endsolid cube\n");
    let ascii_path = dir.path().join("cube.STL");
    std::fs::write(&ascii_path, ascii).unwrap();
    let triangles: Vec<stl_io::Triangle> = f
        .iter()
        .map(|t| stl_io::Triangle {
            normal: stl_io::Vector::new([0.0; 3]),
            vertices: t.map(|i| stl_io::Vector::new(v[i as usize].0.map(|x| x as f32))),
        })
        .collect();
    let binary_path = dir.path().join("binary.stl");
    let mut file = std::fs::File::create(&binary_path).unwrap();
    stl_io::write_stl(&mut file, triangles.iter()).unwrap();
    drop(file);
    for path in [&obj_path, &ascii_path, &binary_path] {
        let mesh = read_mesh(path).unwrap();
        assert_eq!((mesh.vertices.len(), mesh.faces.len()), (8, 12), "{}", path.display());
        assert!((mesh.signed_volume() - 1.0).abs() < 1e-12, "{}", path.display());
    }
    let bad = dir.path().join("cube.ply");
    std::fs::write(&bad, "ply\n").unwrap();
    assert!(read_mesh(&bad).unwrap_err().to_string().contains("must end in .obj or .stl"));
    let broken = dir.path().join("broken.stl");
    std::fs::write(&broken, [7u8; 90]).unwrap();
    assert!(matches!(read_mesh(&broken).unwrap_err(), MeshError::Read { .. }));
    assert!(matches!(read_mesh(&dir.path().join("missing.obj")).unwrap_err(), MeshError::Read { .. }));
}

#[test]
fn the_shipped_meshes_are_closed_with_their_volumes() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
    let tank = read_mesh(&dir.join("cylinder-tank.obj")).unwrap();
    // A 48-gon prism: the polygon's area 48/2 · R² sin(2π/48), times the height.
    let expected = 24.0 * 0.25f64.powi(2) * (2.0 * PI / 48.0).sin() * 0.4;
    assert!((tank.signed_volume() - expected).abs() < 1e-9, "tank volume {}", tank.signed_volume());
    let obstacle = read_mesh(&dir.join("spheric-obstacle.obj")).unwrap();
    assert!((obstacle.signed_volume() - 0.161 * 0.403 * 0.161).abs() < 1e-9);
}

#[test]
fn the_filled_lattice_is_the_lattice_classified_point_by_point() {
    for (mesh, dx) in [(torus(1.0, 0.4, 32, 16), 0.07), (icosphere(2), 0.09)] {
        let lattice = Lattice { origin: Vector::new([0.013, -0.021, 0.007]), spacing: dx };
        let (lo, hi) = mesh.bounds();
        let all = lattice.points_in(lo, hi);
        let inside = mesh.contains_all(&all).unwrap();
        let expected: Vec<Vector<3>> = all.into_iter().zip(inside).filter_map(|(p, i)| i.then_some(p)).collect();
        assert_eq!(volume_points(&mesh, &lattice).unwrap(), expected, "{}", mesh.source_name);
    }
}

#[test]
fn mass_properties_of_a_cube_a_sphere_a_torus_and_a_polygon_are_exact() {
    use crate::geometry::MassProperties;
    // A cube [0,1]³ moved to [2,3]×[0,1]×[0,1]: V = 1, centre (2.5, .5, .5), I = 1/6 on the diagonal.
    let (v, f) = cube();
    let moved: Vec<Vector<3>> = v.iter().map(|x| *x + v3(2.0, 0.0, 0.0)).collect();
    let props = MassProperties::of_mesh(&Mesh::new("cube", moved, f).unwrap());
    assert!((props.volume - 1.0).abs() < 1e-14);
    assert!((props.centre - v3(2.5, 0.5, 0.5)).norm() < 1e-14, "{:?}", props.centre);
    for i in 0..3 {
        for j in 0..3 {
            let expected = if i == j { 1.0 / 6.0 } else { 0.0 };
            assert!((props.inertia_per_density[i][j] - expected).abs() < 1e-14, "{i}{j}: {props:?}");
        }
    }
    // The box formula agrees.
    let boxed = MassProperties::of_box(v3(2.0, 0.0, 0.0), v3(3.0, 1.0, 1.0));
    assert!((boxed.inertia_per_density[1][1] - 1.0 / 6.0).abs() < 1e-15 && boxed.volume == 1.0);
    // A unit sphere: I = 2/5 M R², within its faceting (the volume's 1%).
    let sphere = MassProperties::of_mesh(&icosphere(3));
    assert!(sphere.centre.norm() < 1e-12);
    let expected = 0.4 * sphere.volume;
    for k in 0..3 {
        let i = sphere.inertia_per_density[k][k];
        assert!((i - expected).abs() / expected < 0.01, "sphere I_{k}{k} = {i}, 2/5 V = {expected}");
    }
    // A torus (R = 1, a = 0.4) about its axis z: V (R² + 3a²/4); across: V (R²/2 + 5a²/8).
    let ring = MassProperties::of_mesh(&torus(1.0, 0.4, 64, 32));
    let (axial, across) = (ring.volume * (1.0 + 0.75 * 0.16), ring.volume * (0.5 + 0.625 * 0.16));
    assert!((ring.inertia_per_density[2][2] - axial).abs() / axial < 0.005, "{:?}", ring.inertia_per_density);
    assert!((ring.inertia_per_density[0][0] - across).abs() / across < 0.005, "{:?}", ring.inertia_per_density);
    // A 2 × 1 rectangle about its centre: I_zz = A (a² + b²)/12 = 2·5/12.
    let rectangle =
        Mesh::<2>::polygon("rectangle", [[1.0, 1.0], [3.0, 1.0], [3.0, 2.0], [1.0, 2.0]].map(Vector::new).to_vec())
            .unwrap();
    let r = MassProperties::of_mesh(&rectangle);
    assert!((r.volume - 2.0).abs() < 1e-14 && (r.centre - Vector::new([2.0, 1.5])).norm() < 1e-14);
    assert!((r.inertia_per_density[2][2] - 10.0 / 12.0).abs() < 1e-14, "{r:?}");
    let b = MassProperties::of_box(Vector::new([1.0, 1.0]), Vector::new([3.0, 2.0]));
    assert!((b.inertia_per_density[2][2] - 10.0 / 12.0).abs() < 1e-15);
}
