//! The README's 3-D snippet is an excerpt of `examples/drones.rs`, which CI builds and runs:
//! every line of it is a line of the example, so the two cannot drift apart.

#[test]
fn the_readme_3d_snippet_is_an_excerpt_of_the_drones_example() {
    let readme = include_str!("../../README.md");
    let example = include_str!("../examples/drones.rs");
    let start = readme.find("### Drone swarms in 3-D").expect("the README's 3-D section");
    let block = &readme[start..];
    let block = &block[block.find("```rust").expect("a code block")..];
    let block = &block[block.find('\n').unwrap() + 1..];
    let block = &block[..block.find("```").expect("the block ends")];
    let lines: Vec<&str> = block.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    assert!(lines.len() >= 8, "{block}");
    let example_lines: Vec<&str> = example.lines().map(str::trim).collect();
    for line in lines {
        assert!(example_lines.contains(&line), "not in examples/drones.rs: {line}");
    }
}
