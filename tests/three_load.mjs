// Loads a glTF 2.0 binary with three.js (GLTFLoader, as a browser would),
// plays its first animation to the end and prints, as JSON, the node and mesh
// counts, the clip's length and, for each top-level node (a hand), the world
// position of every `<digit>_tip` node under it.
// Usage: node tests/three_load.mjs FILE.glb
import { readFileSync } from 'node:fs';

const base = new URL('./js/node_modules/three/', import.meta.url);
const THREE = await import(new URL('build/three.module.js', base));
const { GLTFLoader } = await import(new URL('examples/jsm/loaders/GLTFLoader.js', base));
const buf = readFileSync(process.argv[2]);
const data = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
new GLTFLoader().parse(data, '', (gltf) => {
  let meshes = 0, nodes = 0;
  gltf.scene.traverse((o) => { nodes++; if (o.isMesh) meshes++; });
  const clip = gltf.animations[0];
  const action = new THREE.AnimationMixer(gltf.scene).clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  action.getMixer().setTime(clip.duration);
  gltf.scene.updateMatrixWorld(true);
  const hands = {};
  for (const top of gltf.scene.children) {
    const tips = {};
    top.traverse((o) => {
      if (o.name.endsWith('_tip')) {
        const p = new THREE.Vector3();
        o.getWorldPosition(p);
        tips[o.name] = [p.x, p.y, p.z];
      }
    });
    if (Object.keys(tips).length > 0) hands[top.name] = tips;
  }
  console.log(JSON.stringify({ nodes, meshes, tracks: clip.tracks.length, duration: clip.duration, hands }));
}, (e) => { console.error('three.js could not load the file:', e); process.exit(1); });
