//! Strongly connected components of a directed graph (Tarjan): a component of more than one
//! node is a circle of files that import one another.

/// The components of more than one node of the graph on `0..n` with `edges[a]` the nodes `a`
/// points to; each sorted, the list sorted.
pub fn circles(n: usize, edges: &[Vec<usize>]) -> Vec<Vec<usize>> {
    struct State<'a> {
        edges: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(s: &mut State, v: usize) {
        s.index[v] = Some(s.next);
        s.low[v] = s.next;
        s.next += 1;
        s.stack.push(v);
        s.on_stack[v] = true;
        for &w in &s.edges[v] {
            match s.index[w] {
                None => {
                    visit(s, w);
                    s.low[v] = s.low[v].min(s.low[w]);
                }
                Some(iw) if s.on_stack[w] => s.low[v] = s.low[v].min(iw),
                Some(_) => {}
            }
        }
        if Some(s.low[v]) == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack[w] = false;
                component.push(w);
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort_unstable();
                s.out.push(component);
            }
        }
    }
    let mut s = State {
        edges,
        index: vec![None; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if s.index[v].is_none() {
            visit(&mut s, v);
        }
    }
    s.out.sort();
    s.out
}

#[cfg(test)]
mod tests {
    use super::circles;

    #[test]
    fn finds_each_circle_and_no_chain() {
        // 0 -> 1 -> 2 -> 0 is a circle, 3 <-> 4 another, 5 -> 6 a chain, 7 -> 7 a self-loop
        // (one node: not a circle of files), 2 -> 3 joins the two circles one way only.
        let edges = vec![
            vec![1],
            vec![2],
            vec![0, 3],
            vec![4],
            vec![3],
            vec![6],
            vec![],
            vec![7],
        ];
        assert_eq!(circles(8, &edges), vec![vec![0, 1, 2], vec![3, 4]]);
        assert!(circles(3, &[vec![1], vec![2], vec![]]).is_empty());
    }
}
