//! Zero-copy message bus of the ROSI framework on iceoryx2 shared memory (to be built).
