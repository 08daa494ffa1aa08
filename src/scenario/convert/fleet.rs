//! `[followers]`, `[graph]` and `[formation]`: where the followers start,
//! who hears whom (with the leader links), and the formation offsets.

use super::*;

/// The followers' initial states; a random layout without its own seed
/// uses the scenario's `seed`. A third coordinate not given is `third0`
/// (the leader's heading for vessels, its depth in 3-D).
pub(super) fn followers(
    l: &Locator<'_>,
    s: &FollowersSpec,
    p: usize,
    spatial: bool,
    third0: f64,
    seed: u64,
) -> Result<Vec<([f64; 3], [f64; 3])>, InputError> {
    let at_least_one = |n: usize| {
        if n == 0 {
            return Err(l.err("followers.n", "must be at least 1"));
        }
        crate::limits::fleet_fits(n, crate::limits::memory_total())
            .map_err(|why| l.err("followers.n", why))?;
        Ok(n)
    };
    let (points, velocities): (Vec<Vec<f64>>, _) = match s {
        FollowersSpec::Positions(f) => {
            if let Some(n) = f.n {
                if n != f.positions.len() {
                    return Err(l.err(
                        "followers.n",
                        format!("n = {n} but {} positions are given", f.positions.len()),
                    ));
                }
            }
            (f.positions.clone(), &f.velocities)
        }
        FollowersSpec::Grid(f) => {
            let n = at_least_one(f.n)?;
            let origin = finite2(l, "followers.origin", f.origin.unwrap_or([0.0, 0.0]))?;
            let sp = pos(l, "followers.spacing", Some(f.spacing), 0.0)?;
            let pts = generators::grid_layout(n, sp, origin);
            (pts.iter().map(|q| q.to_vec()).collect(), &f.velocities)
        }
        FollowersSpec::Random(f) => {
            let n = at_least_one(f.n)?;
            let origin = finite2(l, "followers.origin", f.origin.unwrap_or([0.0, 0.0]))?;
            let w = pos(l, "followers.width", Some(f.width), 0.0)?;
            let hgt = pos(l, "followers.height", Some(f.height), 0.0)?;
            let pts = generators::random_layout(n, w, hgt, origin, f.seed.unwrap_or(seed));
            (pts.iter().map(|q| q.to_vec()).collect(), &f.velocities)
        }
    };
    if points.is_empty() {
        return Err(l.err("followers.positions", "needs at least one follower"));
    }
    let vels = match velocities {
        None => vec![vec![0.0; p]; points.len()],
        Some(v) => {
            if v.len() != points.len() {
                return Err(l.err(
                    "followers.velocities",
                    format!("{} velocities for {} followers", v.len(), points.len()),
                ));
            }
            v.clone()
        }
    };
    let mut out = Vec::with_capacity(points.len());
    for (k, (q, v)) in points.iter().zip(&vels).enumerate() {
        let field = format!("followers.positions.{k}");
        if !(q.len() == 2 || (q.len() == 3 && p == 3)) {
            let want = if spatial {
                "[x, y] or [x, y, z]"
            } else if p == 3 {
                "[x, y] or [x, y, psi]"
            } else {
                "[x, y]"
            };
            return Err(l.err(
                &field,
                format!("follower {} needs {want}, got {} numbers", k + 1, q.len()),
            ));
        }
        if q.iter().any(|x| !x.is_finite()) {
            return Err(l.err(&field, format!("follower {} position is not finite", k + 1)));
        }
        let vfield = format!("followers.velocities.{k}");
        if !(v.len() == 2 || (v.len() == 3 && p == 3)) || v.iter().any(|x| !x.is_finite()) {
            return Err(l.err(
                &vfield,
                format!("follower {} velocity must be {} finite numbers", k + 1, p),
            ));
        }
        let third = if q.len() == 3 { q[2] } else { third0 };
        out.push((
            [q[0], q[1], third],
            [v[0], v[1], if v.len() == 3 { v[2] } else { 0.0 }],
        ));
    }
    Ok(out)
}

pub(super) fn leader_links(
    l: &Locator<'_>,
    g: &GraphSpec,
    raw: &[[f64; 2]],
    leader_pos: [f64; 2],
) -> Result<Vec<f64>, InputError> {
    let n = raw.len();
    let s = g.links();
    let given = [
        s.leader.is_some(),
        s.leader_all.is_some(),
        s.leader_nearest.is_some(),
    ];
    if given.iter().filter(|&&b| b).count() != 1 {
        return Err(l.err("graph.leader", "give exactly one of graph.leader (one a_i0 per follower), graph.leader_all, graph.leader_nearest"));
    }
    if let Some(v) = s.leader {
        refuse(
            l,
            "graph.leader_weight",
            &s.leader_weight,
            "with graph.leader",
        )?;
        if v.len() != n {
            return Err(l.err(
                "graph.leader",
                format!("{} leader links for {n} followers", v.len()),
            ));
        }
        for (i, &a) in v.iter().enumerate() {
            if !(a.is_finite() && a >= 0.0) {
                return Err(l.err(
                    &format!("graph.leader.{i}"),
                    format!("a_{}0 = {a} must be finite and >= 0", i + 1),
                ));
            }
        }
        Ok(v.to_vec())
    } else if let Some(a) = s.leader_all {
        refuse(
            l,
            "graph.leader_weight",
            &s.leader_weight,
            "with graph.leader_all",
        )?;
        Ok(vec![pos(l, "graph.leader_all", Some(a), 0.0)?; n])
    } else {
        let k = s.leader_nearest.unwrap_or(0);
        if k == 0 || k > n {
            return Err(l.err("graph.leader_nearest", format!("must be in 1..={n}")));
        }
        let a = pos(l, "graph.leader_weight", s.leader_weight, 1.0)?;
        let mut order: Vec<usize> = (0..n).collect();
        let d =
            |i: usize| (raw[i][0] - leader_pos[0]).powi(2) + (raw[i][1] - leader_pos[1]).powi(2);
        order.sort_by(|&i, &j| d(i).total_cmp(&d(j)).then(i.cmp(&j)));
        let mut v = vec![0.0; n];
        for &i in &order[..k] {
            v[i] = a;
        }
        Ok(v)
    }
}

/// The fixed graph; a random graph without its own seed uses the
/// scenario's `seed`.
pub(super) fn graph(
    l: &Locator<'_>,
    g: &GraphSpec,
    raw: &[[f64; 2]],
    leader_pos: [f64; 2],
    seed: u64,
) -> Result<Graph, InputError> {
    let n = raw.len();
    let w = pos(l, "graph.weight", g.links().weight, 1.0)?;
    let leader = leader_links(l, g, raw, leader_pos)?;
    let gen = |e: shoal_graph::GraphError| l.err("graph", e.to_string());
    match g {
        GraphSpec::Ring(_) => generators::ring(n, w, leader).map_err(gen),
        GraphSpec::Path(_) => generators::path(n, w, leader).map_err(gen),
        GraphSpec::Complete(_) => generators::complete(n, w, leader).map_err(gen),
        GraphSpec::Star(s) => {
            let c = s.center.unwrap_or(1);
            if c == 0 || c > n {
                return Err(l.err(
                    "graph.center",
                    format!("follower {c} does not exist (1..={n})"),
                ));
            }
            generators::star(n, c - 1, w, leader).map_err(gen)
        }
        GraphSpec::Knn(s) => {
            generators::knn(raw, s.k, w, leader).map_err(|e| l.err("graph.k", e.to_string()))
        }
        GraphSpec::Radius(s) => {
            let r = pos(l, "graph.radius", Some(s.radius), 0.0)?;
            generators::radius(raw, r, w, leader).map_err(|e| l.err("graph.radius", e.to_string()))
        }
        GraphSpec::Random(s) => {
            let lo = pos(l, "graph.weight_min", s.weight_min, w)?;
            let hi = pos(l, "graph.weight_max", s.weight_max, lo)?;
            generators::random_connected(
                n,
                s.extra.unwrap_or(0),
                (lo, hi),
                s.seed.unwrap_or(seed),
                leader,
            )
            .map_err(gen)
        }
        GraphSpec::Edges(s) => {
            let mut edges = Vec::with_capacity(s.edges.len());
            for (k, e) in s.edges.iter().enumerate() {
                let field = format!("graph.edges.{k}");
                if !(e.len() == 2 || e.len() == 3) {
                    return Err(l.err(
                        &field,
                        "an edge is [i, j] or [i, j, weight] with 1-based followers",
                    ));
                }
                let idx = |x: f64| -> Result<usize, InputError> {
                    if x.fract() != 0.0 || x < 1.0 || x > n as f64 {
                        Err(l.err(&field, format!("follower {x} is not in 1..={n}")))
                    } else {
                        Ok(x as usize - 1)
                    }
                };
                edges.push(Edge::new(
                    idx(e[0])?,
                    idx(e[1])?,
                    if e.len() == 3 { e[2] } else { w },
                ));
            }
            Graph::from_edges(n, &edges, leader).map_err(|e| match e {
                shoal_graph::GraphError::SelfLoop { index, .. }
                | shoal_graph::GraphError::BadWeight { index, .. }
                | shoal_graph::GraphError::Duplicate { index, .. }
                | shoal_graph::GraphError::OutOfRange { index, .. } => {
                    l.err(&format!("graph.edges.{index}"), e.to_string())
                }
                other => l.err("graph", other.to_string()),
            })
        }
    }
}

pub(super) fn formation(
    l: &Locator<'_>,
    f: Option<&schema::FormationSpec>,
    initial: &[([f64; 3], [f64; 3])],
    spatial: bool,
    leader0: &shoal_consensus::LeaderState,
) -> Result<Formation, InputError> {
    let Some(fs) = f else {
        return Ok(Formation::None);
    };
    let n = initial.len();
    let frame = match fs.frame.as_deref().unwrap_or("earth") {
        "earth" => shoal_consensus::OffsetFrame::Earth,
        "leader" => shoal_consensus::OffsetFrame::Leader,
        other => {
            return Err(l.err(
                "formation.frame",
                format!("`{other}` is not one of: earth, leader"),
            ))
        }
    };
    let formation = match (&fs.offsets, fs.from_initial.unwrap_or(false)) {
        (Some(_), true) => {
            return Err(l.err("formation.from_initial", "conflicts with formation.offsets"))
        }
        (None, false) => return Err(l.err("formation", "needs `offsets` or `from_initial = true`")),
        (Some(o), false) => {
            if o.len() != n {
                return Err(l.err(
                    "formation.offsets",
                    format!("{} offsets for {n} followers", o.len()),
                ));
            }
            let mut offsets = Vec::with_capacity(n);
            for (k, d) in o.iter().enumerate() {
                let field = format!("formation.offsets.{k}");
                if !(d.len() == 2 || (d.len() == 3 && spatial)) {
                    let want = if spatial {
                        "[x, y] or [x, y, z]"
                    } else {
                        "[x, y] (a z offset needs a vehicle in 3-D)"
                    };
                    return Err(l.err(
                        &field,
                        format!("offset {} needs {want}, got {} numbers", k + 1, d.len()),
                    ));
                }
                if d.iter().any(|x| !x.is_finite()) {
                    return Err(l.err(&field, format!("must be finite, got {d:?}")));
                }
                offsets.push([d[0], d[1], d.get(2).copied().unwrap_or(0.0)]);
            }
            Formation::new_3d(frame, offsets)
        }
        // The initial shape relative to the leader, in the chosen frame.
        (None, true) => {
            let at: Vec<[f64; 3]> = initial
                .iter()
                .map(|(p, _)| [p[0], p[1], if spatial { p[2] } else { leader0.depth[0] }])
                .collect();
            Formation::from_initial(frame, &at, leader0)
        }
    };
    Ok(formation)
}
