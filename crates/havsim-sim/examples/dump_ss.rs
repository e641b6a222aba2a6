//! Prints the state-space matrices of a model (for the Python prototypes and the scipy peer).
//! `cargo run -p havsim-sim --example dump_ss -- bare`
use havsim_model::Model;
fn main() {
    let g = std::env::args().nth(1).unwrap_or_else(|| "bare".into());
    let m = Model::for_glove(&g).unwrap();
    let ss = m.state_space(&m.sites()).unwrap();
    let row = |v: Vec<f64>| {
        format!(
            "[{}]",
            v.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    let mat = |a: &nalgebra::DMatrix<f64>| {
        format!(
            "[{}]",
            (0..a.nrows())
                .map(|i| row(a.row(i).iter().copied().collect()))
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    println!(
        "{{\"a\":{},\"b\":{},\"c\":{},\"sites\":[{}]}}",
        mat(&ss.a),
        row(ss.b.iter().copied().collect()),
        mat(&ss.c),
        ss.outputs
            .iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(",")
    );
}
