//! Connectivity of a validated, oriented mesh: half-edges (h = 3f + k runs from `t[k]` to `t[k+1]`), their twins,
//! undirected edges, and vertex adjacency for shortest paths.

pub const NONE: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub struct Topo {
    pub positions: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
    /// Twin half-edge, or NONE on an original boundary.
    pub twin: Vec<u32>,
    /// Undirected edge of each half-edge.
    pub edge_of: Vec<u32>,
    /// Endpoints of each undirected edge (a < b).
    pub edges: Vec<[u32; 2]>,
    /// Edge lies on an original mesh boundary.
    pub on_boundary: Vec<bool>,
    /// Vertex adjacency in CSR form: neighbours of v are `adj[adj_start[v]..adj_start[v+1]]` as (vertex, edge).
    pub adj_start: Vec<u32>,
    pub adj: Vec<(u32, u32)>,
}

pub fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Topo {
    pub fn new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Topo {
        let nh = faces.len() * 3;
        let mut keyed: Vec<(u32, u32, u32)> = (0..nh as u32)
            .map(|h| {
                let t = faces[(h / 3) as usize];
                let (a, b) = (t[(h % 3) as usize], t[((h + 1) % 3) as usize]);
                (a.min(b), a.max(b), h)
            })
            .collect();
        keyed.sort_unstable();
        let mut twin = vec![NONE; nh];
        let mut edge_of = vec![0u32; nh];
        let mut edges = Vec::with_capacity(nh / 2 + 1);
        let mut on_boundary = Vec::with_capacity(nh / 2 + 1);
        let mut i = 0;
        while i < keyed.len() {
            let e = edges.len() as u32;
            edges.push([keyed[i].0, keyed[i].1]);
            if i + 1 < keyed.len() && keyed[i + 1].0 == keyed[i].0 && keyed[i + 1].1 == keyed[i].1 {
                let (h, g) = (keyed[i].2, keyed[i + 1].2);
                twin[h as usize] = g;
                twin[g as usize] = h;
                edge_of[h as usize] = e;
                edge_of[g as usize] = e;
                on_boundary.push(false);
                i += 2;
            } else {
                edge_of[keyed[i].2 as usize] = e;
                on_boundary.push(true);
                i += 1;
            }
        }
        let nv = positions.len();
        let mut deg = vec![0u32; nv + 1];
        for e in &edges {
            deg[e[0] as usize] += 1;
            deg[e[1] as usize] += 1;
        }
        let mut adj_start = vec![0u32; nv + 1];
        for v in 0..nv {
            adj_start[v + 1] = adj_start[v] + deg[v];
        }
        let mut fill = adj_start.clone();
        let mut adj = vec![(0u32, 0u32); adj_start[nv] as usize];
        for (k, e) in edges.iter().enumerate() {
            for (a, b) in [(e[0], e[1]), (e[1], e[0])] {
                adj[fill[a as usize] as usize] = (b, k as u32);
                fill[a as usize] += 1;
            }
        }
        Topo {
            positions,
            faces,
            twin,
            edge_of,
            edges,
            on_boundary,
            adj_start,
            adj,
        }
    }

    pub fn nv(&self) -> usize {
        self.positions.len()
    }

    pub fn neighbours(&self, v: u32) -> &[(u32, u32)] {
        &self.adj[self.adj_start[v as usize] as usize..self.adj_start[v as usize + 1] as usize]
    }

    pub fn edge_len(&self, e: u32) -> f64 {
        let [a, b] = self.edges[e as usize];
        dist(self.positions[a as usize], self.positions[b as usize])
    }
}
