/* option_rows_end: closes one expansion of an option .def file (see
 * base/option_rows.h), so the next one may expand it the other way. */
#undef BK_OPTION
#undef BK_OPTION_P
#undef BK_OPTION_WAS
#undef BK_OPTION_MEMBERS
#undef BK_OPTION_STRUCT
