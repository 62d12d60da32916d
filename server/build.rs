// The release binary embeds the front-end bundle: rebuild when `trunk build` replaces it.
fn main() {
    println!("cargo:rerun-if-changed=../dist");
    // Migrations are embedded by `sqlx::migrate!`: a new one must trigger a rebuild.
    println!("cargo:rerun-if-changed=migrations");
}
