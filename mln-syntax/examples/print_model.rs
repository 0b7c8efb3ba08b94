//! Prints a `.mln` file back through the checker and the printer:
//! `cargo run -p mln-syntax --example print_model -- model.mln`.

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: print_model MODEL.mln");
    match mln_syntax::load_model(&path, &mln_syntax::ParseOptions::default()) {
        Ok(model) => print!("{}", mln_syntax::print_model(&model)),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
