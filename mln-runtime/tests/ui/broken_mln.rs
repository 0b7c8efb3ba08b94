// A syntax error in the .mln file is reported with the file's line and column.
mln_runtime::mln!(mod broken = "broken.mln", query = [Cancer]);

fn main() {}
