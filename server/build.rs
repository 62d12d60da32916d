// The release binary embeds the front-end bundle: rebuild when `trunk build` replaces it.
fn main() {
    println!("cargo:rerun-if-changed=../dist");
}
