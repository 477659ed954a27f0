/* The hash of the library's sources and flags (zmpmpc._ckernel.source_tag), given at build time by
   -DZMPMPC_TAG="...": the loader refuses a library built from other sources than those beside it (a stale build). */
#ifndef ZMPMPC_TAG
#define ZMPMPC_TAG ""
#endif
const char *zmpmpc_tag(void);
const char *zmpmpc_tag(void) { return ZMPMPC_TAG; }
