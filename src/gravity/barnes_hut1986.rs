//! The Barnes–Hut octree (Barnes & Hut 1986) with quadrupole moments
//! (Hernquist 1987): gravity of `N` particles in `O(N log N)`.
//!
//! **Build.** The particles are ordered along the z-order (Morton) curve of
//! their positions in the bounding cube (21 bits an axis, ties by index), so
//! every node is a contiguous run of that order: the node of a key prefix
//! splits into the children of the next three bits, down to leaves of at most
//! [`LEAF_SIZE`] particles. The top levels build in parallel; a node's
//! children are always combined in the order of their keys, so the tree and
//! its moments are the same bits for any thread count.
//!
//! **Moments** about each node's centre of mass: the mass `M`, the traceless
//! quadrupole `Q_ab = Σ m (3 s_a s_b − s² δ_ab)`, the node's cube, and the
//! largest softening support of its particles.
//!
//! **Walk.** A node is used whole when `l/d < θ` (`l` its side, `d` the
//! distance to its centre of mass), the particle is outside the node's cube
//! grown by half a side, and no particle of the node is within softening
//! reach (`d` beyond the node's reach plus the larger of the supports): then
//! `a = −G M r/r³ + G [Q r/r⁵ − (5/2)(r·Q·r) r/r⁷]` with `r = x − x_com`.
//! Otherwise it is opened, down to leaves, whose particles act one by one
//! with the kernel-softened force ([`Softening::pair_factor`]). The particles
//! of a node of at most [`GROUP_SIZE`] walk it together (Barnes 1990): the
//! tests are made from the group's bounding box, so they hold for each of its
//! particles, and one walk gives the lists every member then sums in the
//! same order. So each particle's sum is the same bits on any thread count.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use super::price_monaghan2007::Softening;
use crate::math::Vector;
use rayon::prelude::*;

/// The most particles of a leaf.
pub const LEAF_SIZE: usize = 8;

/// The most particles of a group walking the tree together.
pub const GROUP_SIZE: usize = 64;

/// Levels of the z-order key (21 bits an axis in a 64-bit key).
const LEVELS: u32 = 21;

/// Levels built in parallel (8³ = 512 subtrees).
const PARALLEL_LEVELS: u32 = 3;

/// One node of the tree.
#[derive(Clone, Copy, Debug, Default)]
struct Node {
    /// The first particle (in tree order) and one past the last.
    start: u32,
    end: u32,
    /// The first child and the number of children (0 for a leaf).
    first_child: u32,
    children: u8,
    /// The total mass.
    mass: f64,
    /// The centre of mass.
    centre: [f64; 3],
    /// The traceless quadrupole about the centre of mass: xx, xy, xz, yy, yz, zz.
    quadrupole: [f64; 6],
    /// The centre and half side of the node's cube.
    cube_centre: [f64; 3],
    half_side: f64,
    /// The largest distance of a particle of the node from its centre of mass.
    reach: f64,
    /// The largest softening support of its particles.
    max_support: f64,
}

/// The interactions of a walk ([`Tree::interactions`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Interactions {
    /// Particle–node interactions (monopole and quadrupole).
    pub nodes: u64,
    /// Particle–particle interactions (point masses and softened pairs).
    pub particles: u64,
}

impl Interactions {
    /// Both kinds together.
    pub fn total(&self) -> u64 {
        self.nodes + self.particles
    }
}

/// The octree of a set of particles, ready for walks.
#[derive(Clone, Debug)]
pub struct Tree {
    nodes: Vec<Node>,
    /// Particle indices in tree order.
    order: Vec<u32>,
    /// Positions, masses and supports in tree order.
    position: Vec<[f64; 3]>,
    mass: Vec<f64>,
    support: Vec<f64>,
}

/// The z-order key of cell coordinates (21 bits each).
fn morton(cell: [u64; 3]) -> u64 {
    fn spread(mut x: u64) -> u64 {
        x &= 0x1f_ffff;
        x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
        x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
        x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
        x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
        x = (x | (x << 2)) & 0x1249_2492_4924_9249;
        x
    }
    spread(cell[0]) << 2 | spread(cell[1]) << 1 | spread(cell[2])
}

impl Tree {
    /// The tree of particles at `position` with masses `mass` and softening
    /// supports `support` (0: a point mass). Positions must be finite.
    pub fn new(position: &[Vector<3>], mass: &[f64], support: &[f64]) -> Self {
        let n = position.len();
        assert!(mass.len() == n && support.len() == n, "one mass and one support per particle");
        assert!(n < u32::MAX as usize, "at most 2³² − 1 particles");
        let (lo, side) = bounding_cube(position);
        let scale = if side > 0.0 { (1u64 << LEVELS) as f64 / side } else { 0.0 };
        let max_cell = (1u64 << LEVELS) - 1;
        let mut keyed: Vec<(u64, u32)> = position
            .par_iter()
            .enumerate()
            .map(|(i, x)| {
                let cell = std::array::from_fn(|k| (((x[k] - lo[k]) * scale) as u64).min(max_cell));
                (morton(cell), i as u32)
            })
            .collect();
        keyed.par_sort_unstable();
        let order: Vec<u32> = keyed.iter().map(|k| k.1).collect();
        let keys: Vec<u64> = keyed.iter().map(|k| k.0).collect();
        let position: Vec<[f64; 3]> = order.iter().map(|&i| position[i as usize].0).collect();
        let mass: Vec<f64> = order.iter().map(|&i| mass[i as usize]).collect();
        let support: Vec<f64> = order.iter().map(|&i| support[i as usize]).collect();
        let mut tree = Tree { nodes: Vec::new(), order, position, mass, support };
        let root =
            Cell { level: 0, start: 0, end: n, centre: std::array::from_fn(|k| lo[k] + 0.5 * side), half: 0.5 * side };
        tree.nodes = if n == 0 { Vec::new() } else { build(&tree, &keys, root) };
        tree
    }

    /// The number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The accelerations (with `G`) and potentials (per unit mass, with `G`,
    /// the particle's own kernel left out) of every particle, by the tree
    /// with opening angle `theta`, in the particles' input order.
    pub fn field(&self, softening: &Softening, constant: f64, theta: f64) -> (Vec<Vector<3>>, Vec<f64>) {
        self.field_of(&vec![true; self.order.len()], softening, constant, theta)
    }

    /// [`field`](Self::field) of the particles `wanted` (by input index), zero
    /// for the others: each particle's values do not depend on which others
    /// are wanted, so ranks that each want their own get the bits of one
    /// process.
    pub fn field_of(
        &self,
        wanted: &[bool],
        softening: &Softening,
        constant: f64,
        theta: f64,
    ) -> (Vec<Vector<3>>, Vec<f64>) {
        let n = self.order.len();
        assert!(wanted.len() == n, "one flag per particle");
        let mut acceleration = vec![Vector::zeros(); n];
        let mut potential = vec![0.0; n];
        let groups = self.groups();
        let results: Vec<Vec<(usize, [f64; 3], f64)>> = groups
            .par_iter()
            .map(|&g| {
                let node = &self.nodes[g as usize];
                let any = (node.start..node.end).any(|k| wanted[self.order[k as usize] as usize]);
                if any { self.walk_group(node, wanted, softening, theta) } else { Vec::new() }
            })
            .collect();
        for (k, a, phi) in results.into_iter().flatten() {
            let i = self.order[k] as usize;
            acceleration[i] = Vector(a.map(|x| constant * x));
            potential[i] = constant * phi;
        }
        (acceleration, potential)
    }

    /// The nodes that walk the tree as one: the largest with at most
    /// [`GROUP_SIZE`] particles, in tree order.
    fn groups(&self) -> Vec<u32> {
        let mut groups = Vec::new();
        if self.nodes.is_empty() {
            return groups;
        }
        let mut stack = vec![0u32];
        while let Some(id) = stack.pop() {
            let node = &self.nodes[id as usize];
            if node.children == 0 || (node.end - node.start) as usize <= GROUP_SIZE {
                groups.push(id);
            } else {
                for c in (0..node.children as u32).rev() {
                    stack.push(node.first_child + c);
                }
            }
        }
        groups
    }

    /// The interaction lists of `group`: the nodes that act on every particle
    /// of it whole (tested from the group's bounding box, so at least as
    /// strictly as from each particle), and the particles of the opened
    /// leaves, as point masses where beyond both supports and softened
    /// otherwise.
    fn interaction_lists(&self, group: &Node, theta: f64) -> InteractionLists {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut support = 0.0f64;
        for k in group.start as usize..group.end as usize {
            for c in 0..3 {
                lo[c] = lo[c].min(self.position[k][c]);
                hi[c] = hi[c].max(self.position[k][c]);
            }
            support = support.max(self.support[k]);
        }
        let mut lists = InteractionLists::default();
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(id) = stack.pop() {
            let node = &self.nodes[id as usize];
            // The distance from the node's centre of mass to the group's box.
            let d = box_distance(&lo, &hi, node.centre);
            let grown = 1.5 * node.half_side;
            let overlaps = (0..3).all(|c| lo[c] <= node.cube_centre[c] + grown && hi[c] >= node.cube_centre[c] - grown);
            let accepted =
                2.0 * node.half_side < theta * d && !overlaps && d > node.reach + support.max(node.max_support);
            if accepted {
                lists.far.push_node(node);
            } else if node.children == 0 {
                for j in node.start as usize..node.end as usize {
                    let y = self.position[j];
                    // Beyond both supports of every member: a point mass.
                    let beyond = box_distance(&lo, &hi, y) > support.max(self.support[j]);
                    if beyond {
                        lists.near.push([y[0], y[1], y[2], self.mass[j]]);
                    } else {
                        lists.close.push(j, y, self.mass[j], self.support[j]);
                    }
                }
            } else {
                // Children last-first, so the first child is walked first.
                for c in (0..node.children as u32).rev() {
                    stack.push(node.first_child + c);
                }
            }
        }
        lists
    }

    /// The accelerations and potentials (G = 1) of the wanted particles of
    /// `group`, as `(tree index, a, φ)`: one walk gives the group's
    /// interaction lists, then each particle sums them in their order.
    fn walk_group(
        &self,
        group: &Node,
        wanted: &[bool],
        softening: &Softening,
        theta: f64,
    ) -> Vec<(usize, [f64; 3], f64)> {
        let InteractionLists { far, near, close } = self.interaction_lists(group, theta);
        let members = group.start as usize..group.end as usize;
        let targets: Vec<usize> = members.filter(|&k| wanted[self.order[k] as usize]).collect();
        let sums = crate::simd::vectorised(GroupSum { tree: self, targets: &targets, far: &far, near: &near });
        targets
            .iter()
            .zip(sums)
            .map(|(&k, (mut a, mut phi))| {
                self.add_close(k, &close, softening, &mut a, &mut phi);
                (k, a, phi)
            })
            .collect()
    }

    /// How many interactions [`field`](Self::field) sums with opening angle
    /// `theta`: each particle's with every node of its group's list and with
    /// every particle of the opened leaves (itself included, which adds
    /// nothing). The sums' cost, for comparing with other tree codes.
    pub fn interactions(&self, theta: f64) -> Interactions {
        self.groups()
            .par_iter()
            .map(|&g| {
                let group = &self.nodes[g as usize];
                let lists = self.interaction_lists(group, theta);
                let targets = u64::from(group.end - group.start);
                Interactions {
                    nodes: targets * lists.far.len as u64,
                    particles: targets * (lists.near.len + lists.close.index.len()) as u64,
                }
            })
            .reduce(Interactions::default, |a, b| Interactions {
                nodes: a.nodes + b.nodes,
                particles: a.particles + b.particles,
            })
    }

    /// Adds to the acceleration and potential (G = 1) of particle `k` those
    /// of the particles `close` (itself left out), softened where within a
    /// support.
    fn add_close(&self, k: usize, close: &Sources, softening: &Softening, a: &mut [f64; 3], phi: &mut f64) {
        let x = self.position[k];
        let h = self.support[k];
        for s in 0..close.index.len() {
            if close.index[s] as usize == k {
                continue;
            }
            let d = [x[0] - close.x[s], x[1] - close.y[s], x[2] - close.z[s]];
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if r2 == 0.0 {
                continue;
            }
            let r = r2.sqrt();
            let (m, support) = (close.mass[s], close.support[s]);
            let (g, p) = if r >= h.max(support) {
                (m / (r2 * r), -m / r)
            } else {
                (m * softening.pair_factor(r, h, support), m * softening.pair_potential(r, h, support))
            };
            for c in 0..3 {
                a[c] -= g * d[c];
            }
            *phi += p;
        }
    }
}

/// The distance from the box `[lo, hi]` to `x` (0 inside).
fn box_distance(lo: &[f64; 3], hi: &[f64; 3], x: [f64; 3]) -> f64 {
    let gap: [f64; 3] = std::array::from_fn(|c| (lo[c] - x[c]).max(x[c] - hi[c]).max(0.0));
    (gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2]).sqrt()
}

/// Lanes of the interaction sums: sources are taken eight at a time, each
/// lane summing its own, and the lanes added in a fixed order at the end, so
/// the result is the same bits at every vector width and thread count.
const LANES: usize = 8;

/// Sources of a group's interaction list in blocks of [`LANES`], each block
/// `F` quantities by lane: the position's three components first, then the
/// mass, then what else the source carries. The last block is padded with
/// massless sources far away.
#[derive(Default)]
struct Lanes<const F: usize> {
    blocks: Vec<[[f64; LANES]; F]>,
    len: usize,
}

/// Where lane padding sits: far from any particle, with `r²` still finite,
/// so that a massless source there adds exactly nothing.
const FAR_AWAY: f64 = 1e100;

impl<const F: usize> Lanes<F> {
    /// Appends a source's `F` quantities.
    fn push(&mut self, values: [f64; F]) {
        let l = self.len % LANES;
        if l == 0 {
            self.blocks.push(std::array::from_fn(|k| [if k < 3 { FAR_AWAY } else { 0.0 }; LANES]));
        }
        let Some(block) = self.blocks.last_mut() else { return };
        for (quantity, value) in block.iter_mut().zip(values) {
            quantity[l] = value;
        }
        self.len += 1;
    }
}

/// Accepted nodes: x, y, z, the mass, and the quadrupole's xx, xy, xz, yy,
/// yz, zz.
type Multipoles = Lanes<10>;

/// Particles acting as point masses: x, y, z and the mass.
type PointMasses = Lanes<4>;

impl Multipoles {
    /// Appends a node's monopole and quadrupole.
    fn push_node(&mut self, node: &Node) {
        let (c, q) = (node.centre, node.quadrupole);
        self.push([c[0], c[1], c[2], node.mass, q[0], q[1], q[2], q[3], q[4], q[5]]);
    }
}

/// The particles of a group's interaction list, by component.
#[derive(Default)]
struct Sources {
    index: Vec<u32>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    mass: Vec<f64>,
    support: Vec<f64>,
}

impl Sources {
    fn push(&mut self, j: usize, x: [f64; 3], mass: f64, support: f64) {
        self.index.push(j as u32);
        self.x.push(x[0]);
        self.y.push(x[1]);
        self.z.push(x[2]);
        self.mass.push(mass);
        self.support.push(support);
    }
}

/// What acts on the particles of a group: the accepted nodes, the particles
/// acting as point masses, and those within a softening support.
#[derive(Default)]
struct InteractionLists {
    far: Multipoles,
    near: PointMasses,
    close: Sources,
}

/// The sums of a group's far nodes and point-mass particles on each target,
/// as vectorisable work.
struct GroupSum<'a> {
    tree: &'a Tree,
    targets: &'a [usize],
    far: &'a Multipoles,
    near: &'a PointMasses,
}

impl crate::simd::LaneWork for GroupSum<'_> {
    type Output = Vec<([f64; 3], f64)>;
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.targets.iter().map(|&k| lane_sums(self.tree.position[k], self.far, self.near)).collect()
    }
}

/// The acceleration and potential (G = 1) at `x` of the nodes `far`
/// (monopole and quadrupole) and the point masses `near` (a source at `x`
/// itself, the particle, is left out), in lanes.
#[inline(always)]
fn lane_sums(x: [f64; 3], far: &Multipoles, near: &PointMasses) -> ([f64; 3], f64) {
    let mut ax = [0.0f64; LANES];
    let mut ay = [0.0f64; LANES];
    let mut az = [0.0f64; LANES];
    let mut phi = [0.0f64; LANES];
    for b in &far.blocks {
        for l in 0..LANES {
            let (rx, ry, rz) = (x[0] - b[0][l], x[1] - b[1][l], x[2] - b[2][l]);
            let (mass, q) = (b[3][l], [b[4][l], b[5][l], b[6][l], b[7][l], b[8][l], b[9][l]]);
            let qx = q[0] * rx + q[1] * ry + q[2] * rz;
            let qy = q[1] * rx + q[3] * ry + q[4] * rz;
            let qz = q[2] * rx + q[4] * ry + q[5] * rz;
            let rqr = rx * qx + ry * qy + rz * qz;
            let inv = 1.0 / (rx * rx + ry * ry + rz * rz).sqrt();
            let inv2 = inv * inv;
            let inv3 = inv * inv2;
            let inv5 = inv3 * inv2;
            let inv7 = inv5 * inv2;
            let radial = -mass * inv3 - 2.5 * rqr * inv7;
            ax[l] += radial * rx + qx * inv5;
            ay[l] += radial * ry + qy * inv5;
            az[l] += radial * rz + qz * inv5;
            phi[l] += -mass * inv - 0.5 * rqr * inv5;
        }
    }
    for b in &near.blocks {
        for l in 0..LANES {
            let (rx, ry, rz) = (x[0] - b[0][l], x[1] - b[1][l], x[2] - b[2][l]);
            let r2 = rx * rx + ry * ry + rz * rz;
            let inv = 1.0 / r2.sqrt();
            // A source at the particle's own place (itself) adds nothing.
            let m_inv = if r2 > 0.0 { b[3][l] * inv } else { 0.0 };
            let g = m_inv * inv * inv;
            ax[l] -= g * rx;
            ay[l] -= g * ry;
            az[l] -= g * rz;
            phi[l] -= m_inv;
        }
    }
    let total = |lanes: [f64; LANES]| lanes.iter().sum::<f64>();
    ([total(ax), total(ay), total(az)], total(phi))
}

/// The corner and side of the smallest cube holding every point (a little grown).
fn bounding_cube(position: &[Vector<3>]) -> ([f64; 3], f64) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for x in position {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
    }
    if position.is_empty() {
        return ([0.0; 3], 1.0);
    }
    let side = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let side = if side > 0.0 { side * (1.0 + 1e-9) } else { 1.0 };
    (lo, side)
}

/// A cell of the key space during the build.
#[derive(Clone, Copy)]
struct Cell {
    level: u32,
    start: usize,
    end: usize,
    centre: [f64; 3],
    half: f64,
}

/// The nodes of the subtree of `cell`, its root first, children of a node
/// consecutive, with indices relative to the subtree.
fn build(tree: &Tree, keys: &[u64], cell: Cell) -> Vec<Node> {
    let mut node = Node {
        start: cell.start as u32,
        end: cell.end as u32,
        cube_centre: cell.centre,
        half_side: cell.half,
        ..Node::default()
    };
    if cell.end - cell.start <= LEAF_SIZE || cell.level == LEVELS {
        moments_of_particles(tree, &mut node);
        return vec![node];
    }
    // Split by the next three key bits.
    let shift = 3 * (LEVELS - cell.level - 1);
    let mut children = Vec::with_capacity(8);
    let mut at = cell.start;
    for octant in 0..8u64 {
        let end = at + keys[at..cell.end].partition_point(|&key| (key >> shift) & 7 <= octant);
        if end > at {
            let quarter = 0.5 * cell.half;
            let centre = std::array::from_fn(|k| {
                let bit = (octant >> (2 - k)) & 1;
                cell.centre[k] + if bit == 1 { quarter } else { -quarter }
            });
            children.push(Cell { level: cell.level + 1, start: at, end, centre, half: quarter });
        }
        at = end;
    }
    let subtrees: Vec<Vec<Node>> = if cell.level < PARALLEL_LEVELS {
        children.par_iter().map(|&c| build(tree, keys, c)).collect()
    } else {
        children.iter().map(|&c| build(tree, keys, c)).collect()
    };
    // Layout: this node, its children, then each child's descendants.
    node.first_child = 1;
    node.children = subtrees.len() as u8;
    let mut nodes = Vec::with_capacity(1 + subtrees.iter().map(Vec::len).sum::<usize>());
    nodes.push(node);
    nodes.extend(subtrees.iter().map(|s| s[0]));
    let mut next = 1 + subtrees.len();
    for (c, subtree) in subtrees.iter().enumerate() {
        // The child's own children move from index 1 (in its subtree) to `next`.
        let offset = next as u32 - 1;
        if nodes[1 + c].children > 0 {
            nodes[1 + c].first_child += offset;
        }
        for descendant in &subtree[1..] {
            let mut d = *descendant;
            if d.children > 0 {
                d.first_child += offset;
            }
            nodes.push(d);
        }
        next += subtree.len() - 1;
    }
    let children_nodes: Vec<Node> = nodes[1..1 + subtrees.len()].to_vec();
    combine(&mut nodes[0], &children_nodes);
    nodes
}

/// The moments of a leaf from its particles.
fn moments_of_particles(tree: &Tree, node: &mut Node) {
    let range = node.start as usize..node.end as usize;
    let mass: f64 = tree.mass[range.clone()].iter().sum();
    let mut centre = [0.0; 3];
    for j in range.clone() {
        for (sum, x) in centre.iter_mut().zip(tree.position[j]) {
            *sum += tree.mass[j] * x;
        }
    }
    let centre = if mass > 0.0 { centre.map(|x| x / mass) } else { tree.position[node.start as usize] };
    let mut quadrupole = [0.0; 6];
    let (mut reach, mut max_support) = (0.0f64, 0.0f64);
    for j in range {
        let s: [f64; 3] = std::array::from_fn(|c| tree.position[j][c] - centre[c]);
        add_quadrupole(&mut quadrupole, tree.mass[j], s);
        reach = reach.max((s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt());
        max_support = max_support.max(tree.support[j]);
    }
    node.mass = mass;
    node.centre = centre;
    node.quadrupole = quadrupole;
    node.reach = reach;
    node.max_support = max_support;
}

/// Adds `m (3 s_a s_b − s² δ_ab)` to `q`.
fn add_quadrupole(q: &mut [f64; 6], m: f64, s: [f64; 3]) {
    let s2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    q[0] += m * (3.0 * s[0] * s[0] - s2);
    q[1] += m * 3.0 * s[0] * s[1];
    q[2] += m * 3.0 * s[0] * s[2];
    q[3] += m * (3.0 * s[1] * s[1] - s2);
    q[4] += m * 3.0 * s[1] * s[2];
    q[5] += m * (3.0 * s[2] * s[2] - s2);
}

/// A node's moments from its children's (the parallel-axis shift of each
/// child's quadrupole to the parent's centre), in the children's order.
fn combine(node: &mut Node, children: &[Node]) {
    let mass: f64 = children.iter().map(|c| c.mass).sum();
    let mut centre = [0.0; 3];
    for child in children {
        for (sum, x) in centre.iter_mut().zip(child.centre) {
            *sum += child.mass * x;
        }
    }
    let centre = if mass > 0.0 { centre.map(|x| x / mass) } else { children[0].centre };
    let mut quadrupole = [0.0; 6];
    let (mut reach, mut max_support) = (0.0f64, 0.0f64);
    for child in children {
        for (sum, q) in quadrupole.iter_mut().zip(child.quadrupole) {
            *sum += q;
        }
        let s: [f64; 3] = std::array::from_fn(|c| child.centre[c] - centre[c]);
        add_quadrupole(&mut quadrupole, child.mass, s);
        reach = reach.max((s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt() + child.reach);
        max_support = max_support.max(child.max_support);
    }
    node.mass = mass;
    node.centre = centre;
    node.quadrupole = quadrupole;
    node.reach = reach;
    node.max_support = max_support;
}
