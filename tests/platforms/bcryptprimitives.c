/* ProcessPrng for Wine releases without bcryptprimitives.dll (Debian's Wine 8).
 *
 * Every program built by Rust >= 1.78 for Windows imports ProcessPrng from
 * bcryptprimitives.dll (the standard library's source of random bytes, for HashMap keys).
 * Placed beside the test master's .exe, this DLL answers it with RtlGenRandom, exported by
 * advapi32 as SystemFunction036. Windows itself has the real DLL; nothing ships this file.
 *
 * Build: x86_64-w64-mingw32-gcc -shared -O2 -o bcryptprimitives.dll bcryptprimitives.c -ladvapi32
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    while (length > 0) {
        ULONG chunk = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) {
            return FALSE;
        }
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
