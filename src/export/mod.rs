//! Mesh writers: glTF 2.0 and OBJ. Every writer takes `&Mesh` and any `Write`.

pub mod gltf;
pub mod obj;
